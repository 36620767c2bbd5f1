//! Certificates read off an SDP solution: the spectrum of the moment block, the report's
//! eigenvector ("SVD") rounding, the trust box around z, and a lower bound that stays valid
//! when the interior-point dual is slightly infeasible.
//!
//! **Why the box.** x and u are unbounded in the projection, so nothing in Propositions 1–2
//! bounds tr(X), and Heng Yang's correction f_lb = bᵀy + T·min(λ_min(C − Aᵀy), 0) needs such
//! a T. Any complementary δ̂ gives one without cutting off an optimum: an optimum δ* has
//! ‖δ* − z‖²_U ≤ ρ̂ := ‖δ̂ − z‖²_U, and by Cauchy–Schwarz in the U-inner product
//! |δ*ⱼ − zⱼ| ≤ ‖e_j‖_{U⁻¹}‖δ* − z‖_U ≤ √(ρ̂ (U⁻¹)ⱼⱼ) =: rⱼ. The lifted optimum
//! X* = [1; v*][1; v*]ᵀ (v* = δ*, or (s*, δ*) for the MIQP form with s* ∈ {0, 1}ⁿ) is feasible
//! for the relaxation and has tr(X*) = 1 + ‖v*‖² ≤ T := 1 + Σⱼ max(|loⱼ|, |hiⱼ|)² (+ n_λ for s).
//! So for any y, with the multipliers clipped to the sides that exist,
//! ρ* = tr(CX*) = Σᵢ yᵢ tr(AᵢX*) + tr(S X*) ≥ Σᵢ (lᵢ yᵢ⁺ + uᵢ yᵢ⁻) + T·min(λ_min(S), 0),
//! S = C − Σᵢ yᵢAᵢ. The bound is on the problem's optimum ρ*, which is what C3 needs.

use faer::{Mat, Side};
use moment_relax::{BlockKind, SdpProblem};

/// Eigen-data of the order-1 moment block.
#[derive(Debug, Clone)]
pub(crate) struct MomentSpectrum {
    /// Numerical rank: eigenvalues above `rank_tol · λ₁`.
    pub(crate) rank: usize,
    /// λ₂/λ₁ (0 for a 1×1 block).
    pub(crate) ratio: f64,
    /// The first moments X[0][1..] (the relaxation's estimate of the POP variables).
    pub(crate) first_moments: Vec<f64>,
    /// v₁[1..]/v₁[0] for the top eigenvector v₁ (the report's rounding); `None` when
    /// v₁[0] ≈ 0.
    pub(crate) top_vector: Option<Vec<f64>>,
}

/// Spectrum, rank and the two candidate points of the moment block `x0` (side ≥ 1).
pub(crate) fn moment_spectrum(x0: &Mat<f64>, rank_tol: f64) -> Option<MomentSpectrum> {
    let n = x0.nrows();
    if n == 0 || x0.ncols() != n || (0..n).any(|j| (0..n).any(|i| !x0[(i, j)].is_finite())) {
        return None;
    }
    let sym = Mat::from_fn(n, n, |i, j| 0.5 * (x0[(i, j)] + x0[(j, i)]));
    let e = sym.self_adjoint_eigen(Side::Lower).ok()?;
    let s = e.S();
    let l1 = s[n - 1];
    let rank = if l1 > 0.0 { (0..n).filter(|&k| s[k] > rank_tol * l1).count() } else { 0 };
    let ratio = if n >= 2 && l1 > 0.0 { (s[n - 2] / l1).max(0.0) } else { 0.0 };
    let first_moments: Vec<f64> =
        (1..n).map(|j| x0[(0, j)] / x0[(0, 0)].max(f64::MIN_POSITIVE)).collect();
    let u = e.U();
    let v0 = u[(0, n - 1)];
    let top_vector = (v0.abs() > 1e-12).then(|| (1..n).map(|j| u[(j, n - 1)] / v0).collect());
    Some(MomentSpectrum { rank, ratio, first_moments, top_vector })
}

/// The trust box lo ≤ δ ≤ hi around z of half-widths rⱼ = √(ρ̂ (U⁻¹)ⱼⱼ), with λ clipped
/// at 0 (λ ≥ 0 holds for every feasible point). Returns `(lo, hi)` over (x, λ, u).
pub(crate) fn trust_box(
    z: &[f64],
    u_inv_diag: &[f64],
    rho_hat: f64,
    lambda_range: std::ops::Range<usize>,
) -> (Vec<f64>, Vec<f64>) {
    // A relative margin keeps the box valid under roundoff in ρ̂ and in U⁻¹.
    let rho = rho_hat.max(0.0) * (1.0 + 1e-9) + 1e-12;
    let mut lo = Vec::with_capacity(z.len());
    let mut hi = Vec::with_capacity(z.len());
    for (j, (&zj, &dj)) in z.iter().zip(u_inv_diag).enumerate() {
        let r = (rho * dj.max(0.0)).sqrt() * (1.0 + 1e-9);
        let (mut l, h) = (zj - r, zj + r);
        if lambda_range.contains(&j) {
            l = l.max(0.0);
        }
        lo.push(l);
        hi.push(h.max(l));
    }
    (lo, hi)
}

/// Σⱼ max(|loⱼ|, |hiⱼ|)²: a bound on ‖δ‖² over the box.
pub(crate) fn box_norm_sq(lo: &[f64], hi: &[f64]) -> f64 {
    lo.iter().zip(hi).map(|(l, h)| l.abs().max(h.abs()).powi(2)).sum()
}

/// A bound on tr(X_b) at the lifted optimum for a partial moment block over `basis`:
/// Σ_a ∏ⱼ Bⱼ^{2αⱼ} with Bⱼ = max(|loⱼ|, |hiⱼ|) over the box (the entries of X_b* are
/// m_a(δ*)m_b(δ*), so its diagonal is m_a(δ*)²).
pub(crate) fn monomial_trace_bound(
    basis: &[moment_relax::Monomial],
    lo: &[f64],
    hi: &[f64],
) -> f64 {
    basis
        .iter()
        .map(|m| {
            m.vars()
                .iter()
                .map(|&v| {
                    let v = v as usize;
                    lo[v].abs().max(hi[v].abs()).powi(2)
                })
                .product::<f64>()
        })
        .sum()
}

/// A trace bound at the lifted optimum for a partial block of `sdp-tight`: the moment
/// block's [`monomial_trace_bound`], times sup_box |g| ≤ Σ_t |g_t| ∏ⱼ Bⱼ^{αⱼ} for a localizing
/// block of g (its entries are g(δ*)m_a(δ*)m_b(δ*)); `None` for any other kind of block.
pub(crate) fn block_trace_bound(kind: &BlockKind, lo: &[f64], hi: &[f64]) -> Option<f64> {
    match kind {
        BlockKind::PartialMoment { basis } => Some(monomial_trace_bound(basis, lo, hi)),
        BlockKind::PartialLocalizing { g, basis } => {
            let b = |v: u16| lo[v as usize].abs().max(hi[v as usize].abs());
            let sup: f64 = g
                .terms()
                .iter()
                .map(|(m, c)| c.abs() * m.vars().iter().map(|&v| b(v)).product::<f64>())
                .sum();
            Some(sup * monomial_trace_bound(basis, lo, hi))
        }
        _ => None,
    }
}

/// The safe bound of the module doc for an SDP without linear variables, one trace bound
/// T_b per PSD block: `(bᵀy + Σ_b T_b·min(λ_min(S_b), 0), min_b λ_min(S_b))`, or `None` when
/// the SDP has linear variables (no trace bound is known for them), the trace bounds do not
/// match the blocks, or the eigen-solver fails.
pub(crate) fn safe_lower_bound(
    sdp: &SdpProblem,
    y: &[f64],
    trace_bounds: &[f64],
) -> Option<(f64, f64)> {
    if sdp.n_lin() != 0
        || y.len() != sdp.constraints.len()
        || trace_bounds.len() != sdp.blocks.len()
    {
        return None;
    }
    let mut slacks: Vec<Mat<f64>> = sdp.c_blocks.iter().map(|c| c.to_dense()).collect();
    let mut d = sdp.offset;
    for (con, &yi) in sdp.constraints.iter().zip(y) {
        // A multiplier on a side that does not exist would make the bound −∞: drop it (the
        // dual infeasibility it leaves in S is paid by the λ_min term).
        let yc = if yi > 0.0 && con.lower.is_finite() {
            d += con.lower * yi;
            yi
        } else if yi < 0.0 && con.upper.is_finite() {
            d += con.upper * yi;
            yi
        } else {
            continue;
        };
        for (a, s) in con.a_blocks.iter().zip(&mut slacks) {
            subtract(s, a, yc);
        }
    }
    let mut bound = d;
    let mut lmin_all = f64::INFINITY;
    for (s, &t) in slacks.iter().zip(trace_bounds) {
        let n = s.nrows();
        if n == 0 {
            continue;
        }
        let sym = Mat::from_fn(n, n, |i, j| 0.5 * (s[(i, j)] + s[(j, i)]));
        let eig = sym.self_adjoint_eigenvalues(Side::Lower).ok()?;
        let lmin = *eig.first()?;
        if !lmin.is_finite() {
            return None;
        }
        bound += t * lmin.min(0.0);
        lmin_all = lmin_all.min(lmin);
    }
    if !(bound.is_finite() && lmin_all.is_finite()) {
        return None;
    }
    Some((bound, lmin_all))
}

/// s −= y·A for one block.
fn subtract(s: &mut Mat<f64>, a: &moment_relax::SymMatrix, y: f64) {
    let n = s.nrows();
    for &(i, j, v) in &a.entries {
        s[(i, j)] -= y * v;
        if i != j {
            s[(j, i)] -= y * v;
        }
    }
    for t in &a.low_rank {
        let w = 0.5 * y * t.weight;
        for j in 0..n {
            let (aj, bj) = (t.a[j], t.b[j]);
            if aj == 0.0 && bj == 0.0 {
                continue;
            }
            for i in 0..n {
                s[(i, j)] -= w * (t.a[i] * bj + t.b[i] * aj);
            }
        }
    }
}
