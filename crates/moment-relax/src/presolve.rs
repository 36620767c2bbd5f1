//! Range reduction: a PSD block whose constraint matrices all live in a subspace, with an
//! objective strictly convex on its complement, is replaced by a smaller block.
//!
//! Let R be the sum of the column spaces of a block's constraint matrices Aᵢ, T (n × k) an
//! orthonormal basis of R and N (n × (n − k)) one of its complement. In the basis [T N],
//! ⟨Aᵢ, X⟩ = ⟨TᵀAᵢT, X_TT⟩: the constraints see only X_TT, and the objective is
//! ⟨C_TT, X_TT⟩ + 2⟨C_TN, X_TN⟩ + ⟨C_NN, X_NN⟩. When C_NN ≻ 0 the minimum over X_TN, X_NN with
//! X ⪰ 0 is ⟨S, X_TT⟩, S = C_TT − C_TN C_NN⁻¹ C_NT, attained at X = T̂ X_TT T̂ᵀ with
//! T̂ = T + N K, K = −C_NN⁻¹ C_NT: the difference ⟨C, X⟩ − ⟨S, X_TT⟩ is the inner product of X
//! with [C_TN; C_NN] C_NN⁻¹ [C_NT C_NN] ⪰ 0, which vanishes there. So the SDP with the block
//! X_TT of side k and cost S has the **same optimal value**, each of its solutions maps to one
//! of the original, and the dual is unchanged: C − 𝒜ᵀy ⪰ 0 exactly when its Schur complement
//! S − Σ yᵢ TᵀAᵢT ⪰ 0 (C_NN ≻ 0). The same holds for rays, so the infeasible and unbounded
//! statuses carry over.
//!
//! Order-1 moment relaxations of quadratic programs have this shape whenever some directions
//! of the variables enter only the objective (say a least-squares term) and not the
//! constraints: the moment block then shrinks to the constant, the constrained variables and
//! the subspace the rows see. Unit vectors of R are kept as coordinates of the smaller block,
//! so rows on single variables stay single entries.

use faer::{Mat, Side};

use crate::sdp::{SdpConstraint, SdpProblem, SymMatrix};
use crate::solver::{SdpSolution, SdpStatus};

/// Eigenvalues of the normalized Gram matrix Σ ÂᵢÂᵢᵀ (Âᵢ = Aᵢ/‖Aᵢ‖_F) above this fraction of
/// the largest count toward R; those below [`RANGE_OUT`] do not; anything between leaves the
/// block alone (its range is not clear to rounding).
const RANGE_IN: f64 = 1e-10;
const RANGE_OUT: f64 = 1e-13;
/// A unit vector eⱼ counts as lying in R when its squared distance to R is below this.
const UNIT_IN: f64 = 1e-12;
/// Every row must lie in the R found, checked directly: ‖AᵢN‖_F ≤ this · ‖Aᵢ‖_F (the
/// eigenvalue thresholds above are on squared quantities and alone would let a row part of
/// relative size ~1e-7 be dropped).
const ROW_OUT: f64 = 1e-12;
/// C_NN must be positive definite: its smallest eigenvalue above this fraction of ‖C‖_max.
const DEFINITE: f64 = 1e-10;

/// What one reduced block keeps for the recovery.
#[derive(Debug, Clone)]
struct BlockReduction {
    /// T̂ = T + N K (n × k): X = T̂ X̃ T̂ᵀ.
    lift: Mat<f64>,
    /// T (n × k): the dual slack's reduced residual and, for a dual ray, the slack itself
    /// are mapped by it.
    basis: Mat<f64>,
    /// S = C_TT + C_TN K, dense (k × k).
    cost: Mat<f64>,
}

/// An [`SdpProblem`] with every reducible PSD block replaced by its range reduction (module
/// docs), and what maps a solution back.
#[derive(Debug, Clone)]
pub struct RangeReduction {
    reduced: SdpProblem,
    blocks: Vec<Option<BlockReduction>>,
}

impl RangeReduction {
    /// The reduction of `problem`, or `None` when no block reduces (every block's constraints
    /// span it, the range is unclear to rounding, or C is not positive definite on the
    /// complement) and when `problem` fails [`SdpProblem::validate`] (a solver reports that
    /// error).
    pub fn new(problem: &SdpProblem) -> Option<Self> {
        problem.validate().ok()?;
        let mut reduced = problem.clone();
        let mut blocks = Vec::with_capacity(problem.blocks.len());
        let mut any = false;
        for (b, &n) in problem.blocks.iter().enumerate() {
            let red = reduce_block(problem, b, n);
            if let Some((red, c, rows)) = red {
                let k = red.lift.ncols();
                reduced.blocks[b] = k;
                reduced.c_blocks[b] = c;
                for (con, a) in reduced.constraints.iter_mut().zip(rows) {
                    con.a_blocks[b] = a;
                }
                blocks.push(Some(red));
                any = true;
            } else {
                blocks.push(None);
            }
        }
        any.then_some(Self { reduced, blocks })
    }

    /// The reduced SDP.
    pub fn problem(&self) -> &SdpProblem {
        &self.reduced
    }

    /// The sides of the original blocks that were reduced, as (block, original side, new side).
    pub fn reduced_blocks(&self) -> Vec<(usize, usize, usize)> {
        self.blocks
            .iter()
            .enumerate()
            .filter_map(|(b, r)| r.as_ref().map(|r| (b, r.lift.nrows(), r.lift.ncols())))
            .collect()
    }

    /// Maps a solution of [`Self::problem`] to one of `original` (the problem this was built
    /// from): X_b = T̂ X̃_b T̂ᵀ, y unchanged, S_b = C_b − Σ yᵢ A_{i,b} − T R̃ Tᵀ with R̃ the
    /// reduced dual residual S − Σ yᵢ Ãᵢ − S̃ (so S_b's Schur complement on R is S̃ and the dual
    /// residual is kept; for a dual ray the solver's slack is mapped by T), and the objectives
    /// and residuals evaluated on `original`.
    /// A solution or an `original` of other shapes is returned unchanged.
    pub fn recover(&self, original: &SdpProblem, mut sol: SdpSolution) -> SdpSolution {
        if original.blocks.len() != self.blocks.len()
            || original.constraints.len() != self.reduced.constraints.len()
        {
            return sol;
        }
        for (b, red) in self.blocks.iter().enumerate() {
            let (Some(red), Some(x), Some(s)) = (red, sol.x_blocks.get(b), sol.s_blocks.get(b))
            else {
                continue;
            };
            if x.nrows() != red.lift.ncols()
                || s.nrows() != red.lift.ncols()
                || original.blocks[b] != red.lift.nrows()
            {
                continue;
            }
            let x_full = congruence(&red.lift, x);
            let s_full = if sol.status == SdpStatus::Infeasible {
                congruence(&red.basis, s)
            } else {
                let mut z = original.c_blocks[b].to_dense();
                let mut residual = red.cost.clone();
                for ((con, small), &yi) in
                    original.constraints.iter().zip(&self.reduced.constraints).zip(&sol.y)
                {
                    if yi != 0.0 {
                        con.a_blocks[b].add_scaled_to(&mut z, -yi);
                        small.a_blocks[b].add_scaled_to(&mut residual, -yi);
                    }
                }
                let k = residual.nrows();
                for j in 0..k {
                    for i in 0..k {
                        residual[(i, j)] -= s[(i, j)];
                    }
                }
                let lifted = congruence(&red.basis, &residual);
                let n = z.nrows();
                Mat::from_fn(n, n, |i, j| z[(i, j)] - lifted[(i, j)])
            };
            sol.x_blocks[b] = x_full;
            sol.s_blocks[b] = s_full;
        }
        if sol.status != SdpStatus::Infeasible && sol.status != SdpStatus::Unbounded {
            sol.evaluate(original);
        }
        sol
    }
}

/// A reduced row matrix M (k × k, the first `nu` coordinates unit ones) as the interior-point
/// method prices it best: per unit coordinate p one term ½(e_p r_pᵀ + r_p e_pᵀ)·2 with r_p the
/// rest of M's row p (columns after p, half the diagonal), scaled to a largest entry of 1 so
/// that rows sharing a direction share a factor, or a single entry when r_p has one; the block
/// of the dense coordinates as entries. Values at most `drop` are dropped (round-off of TᵀAT).
fn split_terms(m: &Mat<f64>, nu: usize, drop: f64) -> SymMatrix {
    let k = m.nrows();
    let sym = |p: usize, q: usize| 0.5 * (m[(p, q)] + m[(q, p)]);
    let mut out = SymMatrix::zeros(k);
    let value = |p: usize, q: usize| if q == p { 0.5 * m[(p, p)] } else { sym(p, q) };
    for p in 0..nu {
        let mut big = (0, 0.0_f64);
        let mut count = 0;
        for q in p..k {
            let v = value(p, q);
            if v.abs() > drop {
                count += 1;
                if v.abs() > big.1.abs() {
                    big = (q, v);
                }
            }
        }
        match count {
            0 => {}
            1 => {
                let (q, v) = big;
                out.add_entry(p, q, if q == p { 2.0 * v } else { v });
            }
            _ => {
                let scale = big.1;
                let r: Vec<f64> = (0..k)
                    .map(|q| {
                        let v = if q < p { 0.0 } else { value(p, q) };
                        if v.abs() > drop { v / scale } else { 0.0 }
                    })
                    .collect();
                let mut e = vec![0.0; k];
                e[p] = 1.0;
                out.add_outer(2.0 * scale, e, r);
            }
        }
    }
    for q in nu..k {
        for p in nu..=q {
            let v = sym(p, q);
            if v.abs() > drop {
                out.add_entry(p, q, v);
            }
        }
    }
    out
}

/// ‖v‖₂.
fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// L M Lᵀ, symmetrized.
fn congruence(l: &Mat<f64>, m: &Mat<f64>) -> Mat<f64> {
    let full = l * m * l.transpose();
    let n = full.nrows();
    Mat::from_fn(n, n, |i, j| 0.5 * (full[(i, j)] + full[(j, i)]))
}

/// The reduction of block `b` (side n): what the recovery needs, the reduced C and each
/// constraint's reduced matrix.
fn reduce_block(
    problem: &SdpProblem,
    b: usize,
    n: usize,
) -> Option<(BlockReduction, SymMatrix, Vec<SymMatrix>)> {
    if n < 2 {
        return None;
    }
    // G = Σ ÂᵢÂᵢᵀ (Âᵢ = Aᵢ/‖Aᵢ‖_F); its range is R. ÂᵢÂᵢᵀ is the sum of the outer products
    // of Âᵢ's columns, taken over their nonzeros (a row's matrix has a few nonzero columns).
    let mut g = Mat::<f64>::zeros(n, n);
    let mut dense = Mat::<f64>::zeros(n, n);
    let mut nz = Vec::with_capacity(n);
    for con in &problem.constraints {
        let a = &con.a_blocks[b];
        if a.is_empty() {
            continue;
        }
        dense.fill(0.0);
        a.add_scaled_to(&mut dense, 1.0);
        // Normalized by the largest entry first, so that neither the squares nor f2 overflow
        // or underflow.
        let amax = (0..n)
            .map(|j| dense.col_as_slice(j).iter().fold(0.0_f64, |m, v| m.max(v.abs())))
            .fold(0.0_f64, f64::max);
        if amax == 0.0 || !amax.is_finite() {
            continue;
        }
        for j in 0..n {
            dense.col_as_slice_mut(j).iter_mut().for_each(|v| *v /= amax);
        }
        let f2: f64 =
            (0..n).map(|j| dense.col_as_slice(j).iter().map(|v| v * v).sum::<f64>()).sum();
        for j in 0..n {
            let col = dense.col_as_slice(j);
            nz.clear();
            nz.extend((0..n).filter(|&i| col[i] != 0.0));
            for &q in &nz {
                let cq = col[q] / f2;
                for &p in &nz {
                    g[(p, q)] += col[p] * cq;
                }
            }
        }
    }
    let eig = g.self_adjoint_eigen(Side::Lower).ok()?;
    let (lam, v) = (eig.S(), eig.U());
    let top = lam[n - 1];
    if top <= 0.0 {
        return None;
    }
    let mut k = 0;
    for i in 0..n {
        let r = lam[i] / top;
        if r > RANGE_IN {
            k += 1;
        } else if r >= RANGE_OUT {
            return None;
        }
    }
    if k == n || k == 0 {
        return None;
    }
    // The eigenvalues come ascending: the first n − k vectors span R's complement.
    let out = n - k;
    let units: Vec<usize> =
        (0..n).filter(|&j| (0..out).map(|l| v[(j, l)].powi(2)).sum::<f64>() < UNIT_IN).collect();
    let is_unit = {
        let mut m = vec![false; n];
        for &j in &units {
            m[j] = true;
        }
        m
    };
    let rest: Vec<usize> = (0..n).filter(|&j| !is_unit[j]).collect();
    let mut unit_pos = vec![0; n];
    for (c, &j) in units.iter().enumerate() {
        unit_pos[j] = c;
    }
    // R ∩ span(units)⊥ is P_rest R: the range of G on the remaining coordinates.
    let nr = rest.len();
    let g_rest = Mat::from_fn(nr, nr, |i, j| g[(rest[i], rest[j])]);
    let eig_r = g_rest.self_adjoint_eigen(Side::Lower).ok()?;
    let (lr, vr) = (eig_r.S(), eig_r.U());
    let kd = k - units.len();
    if kd > nr {
        return None;
    }
    // The range part of G_rest must have exactly kd clear eigenvalues.
    let top_r = if nr > 0 { lr[nr - 1].max(0.0) } else { 0.0 };
    for i in 0..nr {
        let r = if top_r > 0.0 { lr[i] / top } else { 0.0 };
        let inside = i >= nr - kd;
        if (inside && r <= RANGE_IN) || (!inside && r >= RANGE_OUT) {
            return None;
        }
    }
    // T = [units | dense range directions], N = the remaining directions of `rest`.
    let mut t = Mat::<f64>::zeros(n, k);
    for (c, &j) in units.iter().enumerate() {
        t[(j, c)] = 1.0;
    }
    for c in 0..kd {
        let col = nr - kd + c;
        for (i, &j) in rest.iter().enumerate() {
            t[(j, units.len() + c)] = vr[(i, col)];
        }
    }
    let mut nb = Mat::<f64>::zeros(n, out);
    for c in 0..out {
        for (i, &j) in rest.iter().enumerate() {
            nb[(j, c)] = vr[(i, c)];
        }
    }
    // C in the basis [T N]: C_NN ≻ 0 is required.
    let c = problem.c_blocks[b].to_dense();
    let cmax = (0..n)
        .flat_map(|j| (0..n).map(move |i| (i, j)))
        .fold(0.0_f64, |m, (i, j)| m.max(c[(i, j)].abs()));
    let c_nn = nb.transpose() * &c * &nb;
    let c_nt = nb.transpose() * &c * &t;
    let c_tt = t.transpose() * &c * &t;
    let c_nn_min = c_nn.self_adjoint_eigen(Side::Lower).ok()?.S()[0];
    if c_nn_min <= DEFINITE * cmax.max(f64::MIN_POSITIVE) {
        return None;
    }
    let llt = c_nn.llt(Side::Lower).ok()?;
    let kmat = {
        use faer::linalg::solvers::Solve;
        let mut x = llt.solve(&c_nt);
        for j in 0..k {
            for i in 0..out {
                x[(i, j)] = -x[(i, j)];
            }
        }
        x
    };
    // S = C_TT + C_TN K.
    let s_full = &c_tt + c_nt.transpose() * &kmat;
    let drop = 1e-15 * cmax;
    let s = SymMatrix::from_dense(&s_full, drop);
    let lift = &t + &nb * &kmat;
    // Every row must lie in R: ‖AᵢN‖_F small against ‖Aᵢ‖_F, from its entries and terms.
    let mut an = Mat::<f64>::zeros(n, out);
    for con in &problem.constraints {
        let a = &con.a_blocks[b];
        if a.is_empty() {
            continue;
        }
        an.fill(0.0);
        let mut a2 = 0.0;
        for &(i, j, v) in &a.entries {
            for c in 0..out {
                an[(i, c)] += v * nb[(j, c)];
                if i != j {
                    an[(j, c)] += v * nb[(i, c)];
                }
            }
            a2 += if i == j { v * v } else { 2.0 * v * v };
        }
        for term in &a.low_rank {
            let w = 0.5 * term.weight;
            for c in 0..out {
                let col = nb.col_as_slice(c);
                let na: f64 = col.iter().zip(&term.a).map(|(x, y)| x * y).sum();
                let nbv: f64 = col.iter().zip(&term.b).map(|(x, y)| x * y).sum();
                for i in 0..n {
                    an[(i, c)] += w * (term.a[i] * nbv + term.b[i] * na);
                }
            }
            a2 += (term.weight * norm(&term.a) * norm(&term.b)).powi(2);
        }
        let an2: f64 =
            (0..out).map(|c| an.col_as_slice(c).iter().map(|v| v * v).sum::<f64>()).sum();
        if an2.sqrt() > ROW_OUT * a2.sqrt() {
            return None;
        }
    }
    // Each row's TᵀAT from its entries and terms: row j of T is a unit vector for the unit
    // coordinates and a row of the dense directions otherwise.
    let t_row = |j: usize| -> Vec<(usize, f64)> {
        if is_unit[j] {
            vec![(unit_pos[j], 1.0)]
        } else {
            (units.len()..k).map(|c| (c, t[(j, c)])).filter(|&(_, v)| v != 0.0).collect()
        }
    };
    let t_rows: Vec<Vec<(usize, f64)>> = (0..n).map(t_row).collect();
    let mut m = Mat::<f64>::zeros(k, k);
    let rows: Vec<SymMatrix> = problem
        .constraints
        .iter()
        .map(|con: &SdpConstraint| {
            let a = &con.a_blocks[b];
            if a.is_empty() {
                return SymMatrix::zeros(k);
            }
            m.fill(0.0);
            let mut amax = 0.0_f64;
            for &(i, j, v) in &a.entries {
                amax = amax.max(v.abs());
                for &(p, tp) in &t_rows[i] {
                    for &(q, tq) in &t_rows[j] {
                        m[(p, q)] += v * tp * tq;
                        if i != j {
                            m[(q, p)] += v * tp * tq;
                        }
                    }
                }
            }
            for term in &a.low_rank {
                let project = |v: &[f64]| -> Vec<f64> {
                    (0..k)
                        .map(|c| t.col_as_slice(c).iter().zip(v).map(|(t, v)| t * v).sum())
                        .collect()
                };
                let (ta, tb) = (project(&term.a), project(&term.b));
                let w = 0.5 * term.weight;
                for q in 0..k {
                    for p in 0..k {
                        m[(p, q)] += w * (ta[p] * tb[q] + tb[p] * ta[q]);
                    }
                }
                let big = term.a.iter().chain(&term.b).fold(0.0_f64, |x, v| x.max(v.abs()));
                amax = amax.max(term.weight.abs() * big * big);
            }
            split_terms(&m, units.len(), 1e-14 * amax)
        })
        .collect();
    Some((BlockReduction { lift, basis: t, cost: s_full }, s, rows))
}
