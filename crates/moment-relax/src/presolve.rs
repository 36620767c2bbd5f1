//! Range reduction: a PSD block whose constraint matrices all live in a subspace, with an
//! objective strictly convex on its complement, is replaced by a smaller block.
//!
//! Let R be a subspace holding the column spaces of all of a block's constraint matrices Aᵢ,
//! T (n × k) an orthonormal basis of R and N (n × (n − k)) one of its complement. In the basis
//! [T N],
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
//! the subspace the rows see.
//!
//! R is read off the rows' generators rather than an eigen-decomposition: the coordinates of
//! their entries and single-entry term factors are kept as unit coordinates (so rows on single
//! variables stay single entries), and the other term factors, restricted to the remaining
//! coordinates, are orthonormalized by Gram–Schmidt (two passes) into the dense directions.
//! This R may exceed the sum of the column spaces when terms cancel, which only reduces less;
//! every row is still checked against N directly. On the side-25 block of Proposition 1 it
//! takes 77 µs against 263 µs for the eigen-decomposition of Σ ÂᵢÂᵢᵀ it replaced.

use std::collections::HashMap;

use faer::{Mat, Side};

use crate::hash::MixState;
use crate::sdp::{SdpConstraint, SdpProblem, SymMatrix};
use crate::solver::{SdpSolution, SdpStatus, c_minus_adjoint};

/// R is spanned by the generators of the rows: the coordinates of their entries and of their
/// single-entry term factors (kept as unit coordinates) and their other term factors. A dense
/// generator whose residual off the directions found so far is above this fraction of its norm
/// adds a direction; at most [`RANK_OUT`] it lies in R; in between the block is left alone
/// (its range is not clear to rounding).
const RANK_IN: f64 = 1e-6;
const RANK_OUT: f64 = 1e-11;
/// Every row must lie in the R found, checked directly: ‖AᵢN‖_F ≤ this · ‖Aᵢ‖_F.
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
        Self::new_validated(problem)
    }

    /// [`Self::new`] on a problem known to pass [`SdpProblem::validate`].
    pub(crate) fn new_validated(problem: &SdpProblem) -> Option<Self> {
        let mut blocks = Vec::with_capacity(problem.blocks.len());
        let mut parts = Vec::with_capacity(problem.blocks.len());
        for (b, &n) in problem.blocks.iter().enumerate() {
            match reduce_block(problem, b, n) {
                Some((red, c, rows)) => {
                    blocks.push(Some(red));
                    parts.push(Some((c, rows)));
                }
                None => {
                    blocks.push(None);
                    parts.push(None);
                }
            }
        }
        if blocks.iter().all(Option::is_none) {
            return None;
        }
        let mut reduced = SdpProblem {
            blocks: problem.blocks.clone(),
            n_nonneg: problem.n_nonneg,
            n_free: problem.n_free,
            c_blocks: Vec::with_capacity(problem.blocks.len()),
            c_lin: problem.c_lin.clone(),
            offset: problem.offset,
            constraints: Vec::with_capacity(problem.constraints.len()),
        };
        let mut rows: Vec<Option<std::vec::IntoIter<SymMatrix>>> = Vec::new();
        for (b, part) in parts.into_iter().enumerate() {
            match part {
                Some((c, r)) => {
                    reduced.blocks[b] = c.dim;
                    reduced.c_blocks.push(c);
                    rows.push(Some(r.into_iter()));
                }
                None => {
                    reduced.c_blocks.push(problem.c_blocks[b].clone());
                    rows.push(None);
                }
            }
        }
        for con in &problem.constraints {
            let a_blocks = con
                .a_blocks
                .iter()
                .zip(rows.iter_mut())
                .map(|(a, r)| match r {
                    Some(it) => it.next().unwrap_or_default(),
                    None => a.clone(),
                })
                .collect();
            reduced.constraints.push(SdpConstraint {
                a_blocks,
                a_lin: con.a_lin.clone(),
                lower: con.lower,
                upper: con.upper,
            });
        }
        Some(Self { reduced, blocks })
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
    /// A solution that does not fit [`Self::problem`] ([`SdpSolution::check_shapes`]), or a
    /// malformed `original` or one of other shapes, is returned unchanged; a solution without
    /// some slack block S̃_b gets no S_b.
    pub fn recover(&self, original: &SdpProblem, sol: SdpSolution) -> SdpSolution {
        if original.validate().is_err() {
            return sol;
        }
        self.recover_valid(original, sol)
    }

    /// [`Self::recover`] on an `original` known to pass [`SdpProblem::validate`].
    pub(crate) fn recover_valid(&self, original: &SdpProblem, sol: SdpSolution) -> SdpSolution {
        if !self.fits(original, &sol) {
            return sol;
        }
        let (mut sol, dual) = self.map_back(original, sol);
        if sol.status != SdpStatus::Infeasible && sol.status != SdpStatus::Unbounded {
            // The mapped solution has `original`'s shapes (checked above), the only error.
            let _ = sol.evaluate_with(original, &dual);
        }
        sol
    }

    /// Whether `sol` fits the reduced problem and `original` has the shapes this reduction
    /// was built from (blocks, sides, constraints and linear variables).
    fn fits(&self, original: &SdpProblem, sol: &SdpSolution) -> bool {
        let red = &self.reduced;
        sol.check_shapes(red).is_ok()
            && original.blocks.len() == self.blocks.len()
            && original.constraints.len() == red.constraints.len()
            && (original.n_nonneg, original.n_free) == (red.n_nonneg, red.n_free)
            && self.blocks.iter().enumerate().all(|(b, r)| {
                original.blocks[b] == r.as_ref().map_or(red.blocks[b], |r| r.lift.nrows())
            })
    }

    /// [`Self::recover_valid`] without evaluating the objectives and residuals on `original`
    /// (a caller that maps the solution further evaluates it once, at the end). Alongside,
    /// per block, C_b − Σᵢ yᵢ A_{i,b} on `original` where the slack was built from it (for
    /// [`SdpSolution::evaluate_with`] and the leaf recovery, which need the same matrix).
    pub(crate) fn map_back(
        &self,
        original: &SdpProblem,
        mut sol: SdpSolution,
    ) -> (SdpSolution, Vec<Option<Mat<f64>>>) {
        let mut dual = Vec::new();
        if !self.fits(original, &sol) {
            return (sol, dual);
        }
        dual.resize(self.blocks.len(), None);
        for (b, red) in self.blocks.iter().enumerate() {
            let Some(red) = red else {
                continue;
            };
            sol.x_blocks[b] = congruence(&red.lift, &sol.x_blocks[b]);
            let Some(s) = sol.s_blocks.get(b) else {
                continue;
            };
            let s_full = if sol.status == SdpStatus::Infeasible {
                congruence(&red.basis, s)
            } else {
                let z = c_minus_adjoint(original, b, &sol.y, original.c_blocks[b].to_dense());
                let mut residual = red.cost.clone();
                for (small, &yi) in self.reduced.constraints.iter().zip(&sol.y) {
                    if yi != 0.0 {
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
                let s_full = Mat::from_fn(n, n, |i, j| z[(i, j)] - lifted[(i, j)]);
                dual[b] = Some(z);
                s_full
            };
            sol.s_blocks[b] = s_full;
        }
        (sol, dual)
    }
}

/// The Euclidean norm of `values()` (called twice), scaled by the largest entry first so that
/// neither huge nor tiny entries overflow or underflow when squared.
fn scaled_norm<'a, I: Iterator<Item = &'a f64>>(values: impl Fn() -> I) -> f64 {
    let big = values().fold(0.0_f64, |m, x| m.max(x.abs()));
    if big == 0.0 || !big.is_finite() {
        return big;
    }
    big * values().map(|x| (x / big) * (x / big)).sum::<f64>().sqrt()
}

/// ‖v‖₂ ([`scaled_norm`]).
fn norm(v: &[f64]) -> f64 {
    scaled_norm(|| v.iter())
}

/// ‖M‖_F ([`scaled_norm`]).
fn mat_norm(m: &Mat<f64>) -> f64 {
    scaled_norm(|| (0..m.ncols()).flat_map(|j| m.col_as_slice(j).iter()))
}

/// ‖A‖_F of the matrix itself (its terms may cancel) from the entries E (repeats summed) and
/// terms w_k·sym(a_k b_kᵀ): ‖E‖² + 2Σ_k w_k⟨E, sym_k⟩ + Σ_{k,l} w_k w_l ½((a_k·a_l)(b_k·b_l) +
/// (a_k·b_l)(b_k·a_l)), factors scaled by their largest entries against overflow. For a row
/// whose terms cancel, rounding misstates ‖A‖ by up to ≈ √ε times the terms' size, so the row
/// check ‖AN‖ ≤ 1e-12‖A‖ can at worst accept a part outside R of ≈ 1e-20 of the terms' size,
/// far below their own rounding.
fn frobenius_norm(a: &SymMatrix) -> f64 {
    let mut e = a.entries.clone();
    e.sort_unstable_by_key(|&(i, j, _)| (i, j));
    let mut merged: Vec<(usize, usize, f64)> = Vec::with_capacity(e.len());
    for (i, j, v) in e {
        match merged.last_mut() {
            Some(last) if last.0 == i && last.1 == j => last.2 += v,
            _ => merged.push((i, j, v)),
        }
    }
    // Each term as (scaled a, scaled b, weight × both scales).
    let terms: Vec<(Vec<f64>, Vec<f64>, f64)> = a
        .low_rank
        .iter()
        .filter_map(|t| {
            let (sa, sb) = (norm(&t.a), norm(&t.b));
            (sa > 0.0 && sb > 0.0 && t.weight != 0.0).then(|| {
                let f = |v: &[f64], s: f64| v.iter().map(|x| x / s).collect::<Vec<f64>>();
                (f(&t.a, sa), f(&t.b, sb), t.weight * sa * sb)
            })
        })
        .collect();
    let mut s: f64 = merged.iter().map(|&(i, j, v)| if i == j { v * v } else { 2.0 * v * v }).sum();
    for (k, (ak, bk, wk)) in terms.iter().enumerate() {
        let cross: f64 = merged
            .iter()
            .map(
                |&(i, j, v)| {
                    if i == j { v * ak[i] * bk[i] } else { v * (ak[i] * bk[j] + ak[j] * bk[i]) }
                },
            )
            .sum();
        s += 2.0 * wk * cross;
        for (l, (al, bl, wl)) in terms.iter().enumerate().skip(k) {
            let [aa, bb, ab, ba] = dot4(ak, bk, al, bl);
            let g = 0.5 * (aa * bb + ab * ba);
            s += if l == k { wk * wk * g } else { 2.0 * wk * wl * g };
        }
    }
    s.max(0.0).sqrt()
}

/// ‖v‖₂ as a plain sum of squares where that neither overflows nor underflows, else
/// [`norm`]'s scaled sum.
fn fast_norm(v: &[f64]) -> f64 {
    let s: f64 = v.iter().map(|x| x * x).sum();
    if s.is_finite() && s > 1e-280 { s.sqrt() } else { norm(v) }
}

/// [`frobenius_norm`] in closed form for a matrix of at most one entry and one term
/// E + w·sym(abᵀ): ‖E‖² + 2w⟨E, sym(abᵀ)⟩ + w²·½(‖a‖²‖b‖² + (a·b)²). None when a value or a
/// squared factor norm is outside [1e-60, 1e60] (where a product of the sums could lose digits
/// to underflow; the general routine scales the factors first), when the result is not finite
/// or when the entry and the term cancel to below 1e-8 of their size.
fn small_frobenius_norm(a: &SymMatrix) -> Option<f64> {
    if a.entries.len() > 1 || a.low_rank.len() > 1 {
        return None;
    }
    let safe = |x: f64| (1e-60..=1e60).contains(&x.abs());
    let (mut e2, mut cross, mut t2) = (0.0, 0.0, 0.0);
    if let Some(&(i, j, v)) = a.entries.first() {
        if !safe(v) {
            return None;
        }
        e2 = if i == j { v * v } else { 2.0 * v * v };
        if let Some(t) = a.low_rank.first() {
            cross =
                if i == j { v * t.a[i] * t.b[i] } else { v * (t.a[i] * t.b[j] + t.a[j] * t.b[i]) };
            cross *= 2.0 * t.weight;
        }
    }
    if let Some(t) = a.low_rank.first() {
        let (aa, bb, ab) = (dot(&t.a, &t.a), dot(&t.b, &t.b), dot(&t.a, &t.b));
        if !(safe(t.weight) && safe(aa) && safe(bb)) {
            return None;
        }
        t2 = t.weight * t.weight * 0.5 * (aa * bb + ab * ab);
    }
    let s = e2 + cross + t2;
    let size = e2 + cross.abs() + t2;
    (s.is_finite() && size.is_finite() && size > 1e-280 && s >= 1e-8 * size).then(|| s.sqrt())
}

/// out[d] = Σ_c f[rest[c]]·basis[d][c] for every d, each summed in the order of c from −0 as
/// a plain `sum` would; f's part on `rest` is gathered into `buf` first, and four sums run
/// side by side, since one sum alone stalls on the latency of each of its additions. A part
/// that is zero gives zeros without the products.
fn rest_dots(f: &[f64], rest: &[usize], basis: &[Vec<f64>], buf: &mut Vec<f64>, out: &mut [f64]) {
    buf.clear();
    buf.extend(rest.iter().map(|&j| f[j]));
    if buf.iter().all(|&x| x == 0.0) {
        out.fill(0.0);
        return;
    }
    let x = &buf[..];
    let len = x.len();
    for (qs, os) in basis.chunks(4).zip(out.chunks_mut(4)) {
        if let [q0, q1, q2, q3] = qs {
            let (q0, q1, q2, q3) = (&q0[..len], &q1[..len], &q2[..len], &q3[..len]);
            let mut a = [-0.0_f64; 4];
            for c in 0..len {
                a[0] += x[c] * q0[c];
                a[1] += x[c] * q1[c];
                a[2] += x[c] * q2[c];
                a[3] += x[c] * q3[c];
            }
            os.copy_from_slice(&a);
        } else {
            for (o, q) in os.iter_mut().zip(qs) {
                *o = x.iter().zip(q).map(|(a, b)| a * b).sum();
            }
        }
    }
}

/// [dot(a, c), dot(b, d), dot(a, d), dot(b, c)] over equally long factors, each summed in
/// order from −0 as [`dot`] sums it: one loop with four independent sums, since one sum alone
/// stalls on the latency of each of its additions (the Frobenius norm of a row with many
/// terms is made of these).
fn dot4(a: &[f64], b: &[f64], c: &[f64], d: &[f64]) -> [f64; 4] {
    let n = a.len();
    let (b, c, d) = (&b[..n], &c[..n], &d[..n]);
    let mut s = [-0.0_f64; 4];
    for i in 0..n {
        s[0] += a[i] * c[i];
        s[1] += b[i] * d[i];
        s[2] += a[i] * d[i];
        s[3] += b[i] * c[i];
    }
    s
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// v ← v − Σ_q (qᵀv) q over orthonormal `qs`, twice (classical Gram–Schmidt loses
/// orthogonality once; the second pass restores it to rounding).
fn orthogonalize(v: &mut [f64], qs: &[Vec<f64>]) {
    for _ in 0..2 {
        for q in qs {
            let d = dot(q, v);
            v.iter_mut().zip(q).for_each(|(x, y)| *x -= d * y);
        }
    }
}

/// L M Lᵀ, symmetrized.
fn congruence(l: &Mat<f64>, m: &Mat<f64>) -> Mat<f64> {
    let full = l * m * l.transpose();
    let n = full.nrows();
    Mat::from_fn(n, n, |i, j| 0.5 * (full[(i, j)] + full[(j, i)]))
}

/// The term factors of a row that span its range: both factors of every term whose weight and
/// factors are nonzero.
fn factors(a: &SymMatrix) -> impl Iterator<Item = &[f64]> {
    a.low_rank
        .iter()
        .filter(|t| {
            t.weight != 0.0 && t.a.iter().any(|v| *v != 0.0) && t.b.iter().any(|v| *v != 0.0)
        })
        .flat_map(|t| [t.a.as_slice(), t.b.as_slice()])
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
    // The unit generators: coordinates of entries and single-entry factors.
    let mut is_unit = vec![false; n];
    for con in &problem.constraints {
        let a = &con.a_blocks[b];
        for &(i, j, v) in &a.entries {
            if v != 0.0 {
                is_unit[i] = true;
                is_unit[j] = true;
            }
        }
        for f in factors(a) {
            let mut nz = f.iter().enumerate().filter(|(_, v)| **v != 0.0);
            if let (Some((i, _)), None) = (nz.next(), nz.next()) {
                is_unit[i] = true;
            }
        }
    }
    let units: Vec<usize> = (0..n).filter(|&j| is_unit[j]).collect();
    let rest: Vec<usize> = (0..n).filter(|&j| !is_unit[j]).collect();
    let (nu, nr) = (units.len(), rest.len());
    if nr == 0 {
        return None;
    }
    // Orthonormal directions of R off the unit coordinates, from the dense factors' parts on
    // the remaining coordinates.
    let mut dirs: Vec<Vec<f64>> = Vec::new();
    let mut r = vec![0.0; nr];
    // The first factor seen with each hash of its bits on the remaining coordinates: a repeat
    // (a row's factor that the complementarity row uses again) is in R already. A hash shared
    // by different factors only means the later one is orthogonalized as usual.
    let mut seen: HashMap<u64, &[f64], MixState> = HashMap::default();
    for con in &problem.constraints {
        for f in factors(&con.a_blocks[b]) {
            if dirs.len() == nr {
                return None;
            }
            for (c, &j) in rest.iter().enumerate() {
                r[c] = f[j];
            }
            let key = r.iter().fold(0xcbf2_9ce4_8422_2325_u64, |h, v| {
                (h ^ v.to_bits()).wrapping_mul(0x0000_0100_0000_01b3)
            });
            match seen.get(&key) {
                Some(g) if rest.iter().all(|&j| g[j] == f[j]) => continue,
                Some(_) => {}
                None => {
                    seen.insert(key, f);
                }
            }
            // Relative to the factor's part off the unit coordinates: however small that part
            // is next to the rest of the factor, a new direction in it belongs to R.
            let r_norm = norm(&r);
            if r_norm == 0.0 {
                continue;
            }
            orthogonalize(&mut r, &dirs);
            let rho = norm(&r) / r_norm;
            if rho > RANK_IN {
                let s = 1.0 / norm(&r);
                dirs.push(r.iter().map(|v| v * s).collect());
            } else {
                // In R, unclear to rounding, or not finite (NaN fails both tests).
                let in_r = rho <= RANK_OUT;
                if !in_r {
                    return None;
                }
            }
        }
    }
    let kd = dirs.len();
    let k = nu + kd;
    if k == 0 || kd == nr {
        return None;
    }
    // The complement of the directions within the remaining coordinates.
    let out = nr - kd;
    let mut comp: Vec<Vec<f64>> = Vec::with_capacity(out);
    let mut e = vec![0.0; nr];
    for threshold in [0.5, 1e-3] {
        for c in 0..nr {
            if comp.len() == out {
                break;
            }
            e.fill(0.0);
            e[c] = 1.0;
            orthogonalize(&mut e, &dirs);
            orthogonalize(&mut e, &comp);
            let len = norm(&e);
            if len > threshold {
                comp.push(e.iter().map(|v| v / len).collect());
            }
        }
    }
    if comp.len() != out {
        return None;
    }
    // T = [units | directions], N = the complement, both n × ·.
    let mut t = Mat::<f64>::zeros(n, k);
    for (c, &j) in units.iter().enumerate() {
        t[(j, c)] = 1.0;
    }
    for (d, q) in dirs.iter().enumerate() {
        for (c, &j) in rest.iter().enumerate() {
            t[(j, nu + d)] = q[c];
        }
    }
    let mut nb = Mat::<f64>::zeros(n, out);
    for (d, q) in comp.iter().enumerate() {
        for (c, &j) in rest.iter().enumerate() {
            nb[(j, d)] = q[c];
        }
    }
    // C in the basis [T N]: C_NN ≻ 0 is required.
    let c = problem.c_blocks[b].to_dense();
    let cmax = (0..n)
        .flat_map(|j| (0..n).map(move |i| (i, j)))
        .fold(0.0_f64, |m, (i, j)| m.max(c[(i, j)].abs()));
    let cn = &c * &nb;
    let c_nn = nb.transpose() * &cn;
    let c_nt = cn.transpose() * &t;
    let c_tt = t.transpose() * &c * &t;
    // λ_min(C_NN) > τ exactly when C_NN − τI has a Cholesky factor, a fraction of an
    // eigen-decomposition's work.
    let tau = DEFINITE * cmax.max(f64::MIN_POSITIVE);
    let shifted = Mat::from_fn(out, out, |i, j| c_nn[(i, j)] - if i == j { tau } else { 0.0 });
    if shifted.llt(Side::Lower).is_err() {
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
    // An entry of S is dropped only at the round-off of its own terms, |S_ij| ≤ 1e-15
    // (|C_TT|_ij + (|C_TN||K|)_ij): a tolerance relative to C's largest entry deleted genuine
    // coefficients of widely scaled objectives.
    let abs = |m: &Mat<f64>| Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)].abs());
    let scale = abs(&c_tt) + abs(&c_nt).transpose() * abs(&kmat);
    let s = {
        let mut s = SymMatrix::zeros(k);
        for j in 0..k {
            for i in 0..=j {
                let v = 0.5 * (s_full[(i, j)] + s_full[(j, i)]);
                if v.abs() > 1e-15 * scale[(i, j)].max(scale[(j, i)]) {
                    s.entries.push((i, j, v));
                }
            }
        }
        s
    };
    let lift = &t + &nb * &kmat;
    let finite =
        |m: &Mat<f64>| (0..m.ncols()).all(|j| m.col_as_slice(j).iter().all(|v| v.is_finite()));
    if !finite(&s_full) || !finite(&lift) {
        return None;
    }
    // Every row must lie in R: ‖AᵢN‖_F small against ‖Aᵢ‖_F. Entries live on unit
    // coordinates, where N vanishes; a term w·½(abᵀ + baᵀ) gives w·½(a (Nᵀb)ᵀ + b (Nᵀa)ᵀ).
    // The triangle inequality over these rank-one parts bounds ‖AᵢN‖_F cheaply; a row whose
    // bound passes needs no n × (n − k) product, and only the others get the exact test.
    let mut gather = Vec::with_capacity(nr);
    let mut project_n = |f: &[f64], dst: &mut [f64]| rest_dots(f, &rest, &comp, &mut gather, dst);
    let (mut na, mut nbv) = (vec![0.0; out], vec![0.0; out]);
    let mut an = Mat::<f64>::zeros(0, 0);
    for con in &problem.constraints {
        let a = &con.a_blocks[b];
        if a.low_rank.is_empty() {
            continue;
        }
        let a_norm = small_frobenius_norm(a).unwrap_or_else(|| frobenius_norm(a));
        let mut bound = 0.0;
        for term in &a.low_rank {
            project_n(&term.a, &mut na);
            project_n(&term.b, &mut nbv);
            bound += 0.5
                * term.weight.abs()
                * (fast_norm(&term.a) * fast_norm(&nbv) + fast_norm(&term.b) * fast_norm(&na));
        }
        if bound <= ROW_OUT * a_norm {
            continue;
        }
        if an.nrows() != n {
            an = Mat::<f64>::zeros(n, out);
        }
        an.fill(0.0);
        for term in &a.low_rank {
            project_n(&term.a, &mut na);
            project_n(&term.b, &mut nbv);
            let w = 0.5 * term.weight;
            for d in 0..out {
                let (x, y) = (w * nbv[d], w * na[d]);
                if x == 0.0 && y == 0.0 {
                    continue;
                }
                for i in 0..n {
                    an[(i, d)] += term.a[i] * x + term.b[i] * y;
                }
            }
        }
        let an_norm = mat_norm(&an);
        let inside = an_norm <= ROW_OUT * a_norm; // false for NaN
        if !inside {
            return None;
        }
    }
    // Each row's TᵀAT: entries on unit coordinates stay entries, a term's factors are mapped
    // by Tᵀ (a factor shared by several rows stays one factor of the interior-point method's
    // dictionary). Scaling factors to a largest entry of 1 to share more was tried: one of the
    // 60 public Proposition 2 relaxations then ended Inaccurate.
    let mut unit_pos = vec![usize::MAX; n];
    for (c, &j) in units.iter().enumerate() {
        unit_pos[j] = c;
    }
    let mut gather = Vec::with_capacity(nr);
    let mut project_t = |f: &[f64]| -> Vec<f64> {
        let mut v = vec![0.0; k];
        for (c, &j) in units.iter().enumerate() {
            v[c] = f[j];
        }
        // A direction component below 1e-15 of the factor's part off the unit coordinates is
        // the round-off of a zero inner product (the unit components are exact copies).
        let f_rest = rest.iter().fold(0.0_f64, |m, &j| m.max(f[j].abs()));
        // A factor on unit coordinates only (most of them) has no direction components.
        if f_rest != 0.0 {
            rest_dots(f, &rest, &dirs, &mut gather, &mut v[nu..]);
            for x in &mut v[nu..] {
                if x.abs() <= 1e-15 * f_rest {
                    *x = 0.0;
                }
            }
        }
        v
    };
    let rows: Vec<SymMatrix> = problem
        .constraints
        .iter()
        .map(|con| {
            let a = &con.a_blocks[b];
            let mut m = SymMatrix::zeros(k);
            for &(i, j, v) in &a.entries {
                // A zero entry marked no unit coordinate; it is dropped.
                if v != 0.0 {
                    m.add_entry(unit_pos[i], unit_pos[j], v);
                }
            }
            for term in &a.low_rank {
                let (ta, tb) = (project_t(&term.a), project_t(&term.b));
                if term.weight != 0.0
                    && ta.iter().any(|x| *x != 0.0)
                    && tb.iter().any(|x| *x != 0.0)
                {
                    m.add_outer(term.weight, ta, tb);
                }
            }
            m
        })
        .collect();
    Some((BlockReduction { lift, basis: t, cost: s_full }, s, rows))
}
