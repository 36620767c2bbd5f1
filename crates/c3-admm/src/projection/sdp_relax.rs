//! The three projections as polynomial optimization problems, lifted by `moment-relax`.
//!
//! Nothing here writes an SDP matrix: each relaxation is a [`Pop`] (objective, rows g ≥ 0,
//! equalities h = 0, optional bounds) plus, for `sdp-tight`, products of affine forms added
//! through [`Relaxation::add_affine_product`]. `moment-relax` emits C and the Aᵢ; the tests
//! compare them with the report's matrices (4)–(10) and (14)–(24).

use lcs_model::Dims;
use moment_relax::{
    AffineForm, Monomial, Polynomial, Pop, RelaxError, RelaxOptions, Relaxation, SymMatrix,
};

use super::ProjectionSetup;
use super::coords::Coordinates;

/// Where δ = (x, λ, u) sits among the POP's variables: at `offset` (0 for `sdp-lcp` and
/// `sdp-tight`; n_λ for `sdp-miqp`, whose variables are (s, x, λ, u) so that the moment
/// matrix is the report's Y = [1, s, x, λ, u]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Layout {
    pub(crate) dims: Dims,
    pub(crate) offset: usize,
}

impl Layout {
    /// Number of POP variables.
    pub(crate) fn n(&self) -> usize {
        self.offset + self.dims.n_z()
    }

    /// POP index of δ_j (j over (x, λ, u)).
    pub(crate) fn delta(&self, j: usize) -> usize {
        self.offset + j
    }

    /// POP index of λ_i.
    pub(crate) fn lambda(&self, i: usize) -> usize {
        self.offset + self.dims.n_x + i
    }
}

/// The variables a POP is written in: δ itself (at a [`Layout`]), or the complementarity
/// coordinates v = (λ, w_B) of the `sdp_coords` module after `offset` leading variables
/// (the s of `sdp-miqp`).
#[derive(Debug, Clone, Copy)]
pub(crate) enum Space<'a> {
    Original(Layout),
    Reduced { coords: &'a Coordinates, offset: usize },
}

impl Space<'_> {
    /// Number of POP variables.
    pub(crate) fn n(&self) -> usize {
        match self {
            Space::Original(l) => l.n(),
            Space::Reduced { coords, offset } => offset + coords.n_v(),
        }
    }

    /// wᵢ as an affine form on the POP's variables.
    pub(crate) fn w(&self, setup: &ProjectionSetup, i: usize) -> AffineForm {
        match self {
            Space::Original(l) => slack_form(setup, *l, i),
            Space::Reduced { coords, offset } => {
                let (c0, a) = coords.w_form(i);
                let mut coeffs = vec![0.0; *offset];
                coeffs.extend_from_slice(a);
                AffineForm::new(c0, coeffs)
            }
        }
    }

    /// λᵢ as an affine form on the POP's variables (λ leads v, as it follows x in δ).
    pub(crate) fn lambda(&self, i: usize) -> AffineForm {
        match self {
            Space::Original(l) => lambda_form(*l, i),
            Space::Reduced { offset, .. } => AffineForm::var(self.n(), offset + i),
        }
    }

    /// The lifted objective C (constant at (0, 0)) of the order-1 moment matrix over
    /// [1, POP variables] in complementarity coordinates, written directly from (S, g, c₀):
    /// the linear functional of [`Space::objective`] (the unit tests compare the two), without
    /// building the polynomial, for the per-target path. `None` in δ.
    pub(crate) fn objective_matrix(&self, z: &[f64]) -> Option<SymMatrix> {
        let Space::Reduced { coords, offset } = self else { return None };
        let (s, g, c0) = coords.objective(z);
        let nv = coords.n_v();
        let at = |i: usize| 1 + offset + i;
        let mut c = SymMatrix::zeros(1 + offset + nv);
        c.entries.reserve(1 + nv + nv * (nv + 1) / 2);
        c.add_entry(0, 0, c0);
        for i in 0..nv {
            c.add_entry(0, at(i), g[i]);
            for j in i..nv {
                c.add_entry(at(i), at(j), s[(i, j)]);
            }
        }
        Some(c)
    }

    /// The lifted objective C of `relaxation` (order 1, over this space) for the target z,
    /// constant at (0, 0): [`Space::objective_matrix`] in complementarity coordinates, else the
    /// linear functional of [`Space::objective`].
    pub(crate) fn lifted_objective(
        &self,
        setup: &ProjectionSetup,
        relaxation: &Relaxation,
        z: &[f64],
    ) -> Result<SymMatrix, RelaxError> {
        if let Some(c) = self.objective_matrix(z) {
            return Ok(c);
        }
        let (mut c, c0) = relaxation.linear_functional(&self.objective(setup, z))?;
        c.add_entry(0, 0, c0);
        Ok(c)
    }

    /// The objective: (δ − z)ᵀU(δ − z), or its minimum over the eliminated directions.
    pub(crate) fn objective(&self, setup: &ProjectionSetup, z: &[f64]) -> Polynomial {
        match self {
            Space::Original(l) => objective(setup, *l, z),
            Space::Reduced { coords, offset } => {
                let (s, g, c0) = coords.objective(z);
                let nv = coords.n_v();
                let v = |i: usize| (offset + i) as u16;
                let mut terms = Vec::with_capacity(nv * (nv + 3) / 2 + 1);
                for i in 0..nv {
                    terms.push((Monomial::var(v(i)), 2.0 * g[i]));
                    terms.push((Monomial::from_vars(vec![v(i); 2]), s[(i, i)]));
                    for j in i + 1..nv {
                        terms.push((Monomial::from_vars(vec![v(i), v(j)]), 2.0 * s[(i, j)]));
                    }
                }
                terms.push((Monomial::one(), c0));
                Polynomial::from_terms(terms)
            }
        }
    }
}

fn var(i: usize) -> Monomial {
    Monomial::var(i as u16)
}

/// (δ − z)ᵀU(δ − z) on the POP's variables: Σ Uᵢⱼδᵢδⱼ − 2(Uz)ᵀδ + zᵀUz.
pub(crate) fn objective(setup: &ProjectionSetup, layout: Layout, z: &[f64]) -> Polynomial {
    let nz = layout.dims.n_z();
    let u = &setup.u;
    let mut terms = Vec::with_capacity(nz * (nz + 3) / 2 + 1);
    let mut zuz = 0.0;
    for i in 0..nz {
        let mut uz = 0.0;
        for j in 0..nz {
            uz += u[(i, j)] * z[j];
        }
        zuz += z[i] * uz;
        terms.push((var(layout.delta(i)), -2.0 * uz));
        terms.push((Monomial::from_vars(vec![layout.delta(i) as u16; 2]), u[(i, i)]));
        for j in i + 1..nz {
            let m = Monomial::from_vars(vec![layout.delta(i) as u16, layout.delta(j) as u16]);
            terms.push((m, u[(i, j)] + u[(j, i)]));
        }
    }
    terms.push((Monomial::one(), zuz));
    Polynomial::from_terms(terms)
}

/// wᵢ = Eᵢx + Fᵢλ + Hᵢu + cᵢ as an affine form on the POP's variables.
pub(crate) fn slack_form(setup: &ProjectionSetup, layout: Layout, i: usize) -> AffineForm {
    let Dims { n_x, n_lambda: nl, n_u } = layout.dims;
    let mut a = vec![0.0; layout.n()];
    for j in 0..n_x {
        a[layout.delta(j)] = setup.e[(i, j)];
    }
    for j in 0..nl {
        a[layout.delta(n_x + j)] = setup.f[(i, j)];
    }
    for j in 0..n_u {
        a[layout.delta(n_x + nl + j)] = setup.h[(i, j)];
    }
    AffineForm::new(setup.c[i], a)
}

/// λᵢ as an affine form on the POP's variables.
pub(crate) fn lambda_form(layout: Layout, i: usize) -> AffineForm {
    AffineForm::var(layout.n(), layout.lambda(i))
}

/// Proposition 1 (LCP-based SDP): rows wᵢ ≥ 0 (i = 1..n_λ, the report's A₁,ᵢ), then λᵢ ≥ 0
/// (A₂,ᵢ), and the single summed equation λᵀw = 0 (A₃); no bounds. In
/// `Space::Original(Layout { offset: 0, .. })` these are the report's variables.
pub(crate) fn lcp_pop(setup: &ProjectionSetup, space: Space<'_>, z: &[f64]) -> Pop {
    let nl = setup.dims.n_lambda;
    let mut pop = Pop::new(space.n(), space.objective(setup, z));
    for i in 0..nl {
        pop = pop.inequality(space.w(setup, i).to_polynomial());
    }
    for i in 0..nl {
        pop = pop.inequality(space.lambda(i).to_polynomial());
    }
    let mut comp = Polynomial::zero();
    for i in 0..nl {
        comp = comp + space.lambda(i).to_polynomial() * space.w(setup, i).to_polynomial();
    }
    if nl > 0 {
        pop = pop.equality(comp);
    }
    pop
}

/// Proposition 2 (MIQP-based SDP) on (s, x, λ, u) (or (s, v)): Msᵢ − wᵢ ≥ 0 (the report's
/// D₁,ᵢ with the sign turned so the row reads g ≥ 0), wᵢ ≥ 0 (D₂,ᵢ), M(1 − sᵢ) − λᵢ ≥ 0
/// (D₃,ᵢ), λᵢ ≥ 0 (D₄,ᵢ), and sᵢ² − sᵢ = 0 (D₅,ᵢ); no bounds. The space's offset must be
/// n_λ (s first).
pub(crate) fn miqp_pop(setup: &ProjectionSetup, space: Space<'_>, z: &[f64]) -> Pop {
    let nl = setup.dims.n_lambda;
    let m = setup.big_m;
    let s = |i: usize| Polynomial::var(i as u16);
    let mut pop = Pop::new(space.n(), space.objective(setup, z));
    for i in 0..nl {
        pop = pop.inequality(m * s(i) - space.w(setup, i).to_polynomial());
    }
    for i in 0..nl {
        pop = pop.inequality(space.w(setup, i).to_polynomial());
    }
    for i in 0..nl {
        pop = pop.inequality(m - m * s(i) - space.lambda(i).to_polynomial());
    }
    for i in 0..nl {
        pop = pop.inequality(space.lambda(i).to_polynomial());
    }
    for i in 0..nl {
        pop = pop.equality(&s(i) * &s(i) - s(i));
    }
    pop
}

/// Proposition 2 with s projected out (the `sdp_elim` module): on the space's variables
/// (offset 0, no s), the rows wᵢ ≥ 0 (i = 1..n_λ), λᵢ ≥ 0, then, with `caps`,
/// M − λᵢ − wᵢ ≥ 0: the condition for an sᵢ ∈ [0, 1] with Msᵢ ≥ wᵢ and M(1 − sᵢ) ≥ λᵢ to
/// exist.
pub(crate) fn miqp_eliminated_pop(
    setup: &ProjectionSetup,
    space: Space<'_>,
    z: &[f64],
    caps: bool,
) -> Pop {
    let nl = setup.dims.n_lambda;
    let m = setup.big_m;
    let mut pop = Pop::new(space.n(), space.objective(setup, z));
    for i in 0..nl {
        pop = pop.inequality(space.w(setup, i).to_polynomial());
    }
    for i in 0..nl {
        pop = pop.inequality(space.lambda(i).to_polynomial());
    }
    if caps {
        for i in 0..nl {
            let sum = space.lambda(i).to_polynomial() + space.w(setup, i).to_polynomial();
            pop = pop.inequality(Polynomial::constant(m) - sum);
        }
    }
    pop
}

/// Which additions `sdp-tight` makes to the rows w ≥ 0, λ ≥ 0 (see
/// [`super::TightOptions`]), with the trust box already computed.
pub(crate) struct TightParts<'a> {
    pub(crate) per_pair: bool,
    pub(crate) summed: bool,
    pub(crate) rlt: bool,
    /// With `rlt`: `Some(mask)` adds only the products k of [`rlt_pairs`] with `mask[k]`;
    /// `None` adds all of them.
    pub(crate) rlt_mask: Option<&'a [bool]>,
    /// `Some((lo, hi, w_hi))` adds the box lo ≤ δ ≤ hi with its bound products
    /// (hiⱼ − δⱼ)(δⱼ − loⱼ) ≥ 0 and the row-cap products wᵢ(w_hiᵢ − wᵢ) ≥ 0.
    pub(crate) bounds: Option<(&'a [f64], &'a [f64], &'a [f64])>,
    /// `Some(max_clique)` adds the partial order-2 block of every pair whose clique
    /// (see [`order2_clique`]) has at most `max_clique` variables.
    pub(crate) order2: Option<usize>,
}

/// The clique V_i of pair i: λᵢ and every δⱼ with a nonzero coefficient in wᵢ, as sorted
/// indices over δ = (x, λ, u).
pub(crate) fn order2_clique(setup: &ProjectionSetup, i: usize) -> Vec<usize> {
    let layout = Layout { dims: setup.dims, offset: 0 };
    let w = slack_form(setup, layout, i);
    let li = layout.lambda(i);
    (0..layout.n()).filter(|&j| j == li || w.coeffs[j] != 0.0).collect()
}

/// The partial order-2 block of pair i: the moment matrix over [1, δ_V, λᵢδ_V] (V the
/// clique of [`order2_clique`]) with the multiplied complementarity L(λᵢwᵢ·m) = 0, i.e. the
/// rows of the order-2 Lasserre relaxation restricted to V (wᵢ only involves V and λᵢ ∈ V).
///
/// That block is singular at every feasible point: λᵢwᵢ = cᵢλᵢ + Σ_k a_k λᵢδ_k lies in the
/// span of its basis and vanishes on the complementarity set, so no interior point exists
/// and the interior-point method stalls (measured: `Failed`/`Inaccurate` on the pivoting
/// instances). The change of basis that swaps λᵢδ_{k*} (k* the largest |a_k|) for λᵢwᵢ makes
/// the λᵢwᵢ row zero, so the block is PSD exactly when the block over the reduced basis
/// [1, δ_V, λᵢδ_{V∖k*}] is, with the equalities L(λᵢwᵢ·m) = 0 kept where every moment they
/// use is held by a block (the others contain a moment found nowhere else, so they constrain
/// nothing). The relaxation is the same; the reduced block has interior points.
fn add_order2_block(
    relax: &mut Relaxation,
    lam: &AffineForm,
    w: &AffineForm,
    li: usize,
    clique: &[usize],
    with_unit: bool,
) -> Result<(), RelaxError> {
    let Some(k_star) = clique
        .iter()
        .copied()
        .filter(|&j| w.coeffs[j] != 0.0)
        .max_by(|&a, &b| w.coeffs[a].abs().total_cmp(&w.coeffs[b].abs()))
    else {
        // wᵢ is a constant: λᵢwᵢ = cᵢλᵢ is already linear, nothing to lift.
        return Ok(());
    };
    let lv = var(li);
    let mut basis = vec![Monomial::one()];
    basis.extend(clique.iter().map(|&j| var(j)));
    basis.extend(clique.iter().filter(|&&j| j != k_star).map(|&j| lv.mul(&var(j))));
    relax.add_moment_block(&basis)?;
    let comp = lam.to_polynomial() * w.to_polynomial();
    for m in &basis[usize::from(!with_unit)..] {
        let p = comp.mul_monomial(m);
        if p.terms().iter().all(|(t, _)| t.is_one() || relax.moment_location(t).is_some()) {
            relax.add_polynomial_constraint(&p, 0.0, 0.0)?;
        }
    }
    // The localizing matrix of λᵢ ≥ 0 over [1, δ_V] has wᵢ in its kernel at every feasible
    // point (λᵢwᵢ² = 0), so by the same change of basis it is taken over [1, δ_{V∖k*}]; its
    // entries L(λᵢδ_aδ_b) are moments of the block above.
    let mut loc = vec![Monomial::one()];
    loc.extend(clique.iter().filter(|&&j| j != k_star).map(|&j| var(j)));
    relax.add_localizing_block(&lam.to_polynomial(), &loc)?;
    Ok(())
}

/// The nonnegative rows of `sdp-tight`: w₁..w_{n_λ}, then λ₁..λ_{n_λ}.
pub(crate) fn tight_rows(setup: &ProjectionSetup, space: Space<'_>) -> Vec<AffineForm> {
    let nl = setup.dims.n_lambda;
    (0..nl).map(|i| space.w(setup, i)).chain((0..nl).map(|i| space.lambda(i))).collect()
}

/// The RLT products of `sdp-tight`, as pairs (a, b), a < b, of indices into
/// [`tight_rows`]: every pair of distinct rows except the complementary ones (a, a + n_λ),
/// which are already equalities when `per_pair` is on (≥ 0 is implied by the RLT itself
/// otherwise, so they are kept then).
pub(crate) fn rlt_pairs(nl: usize, per_pair: bool) -> Vec<(usize, usize)> {
    let mut out = Vec::with_capacity(nl * (2 * nl - 1));
    for a in 0..2 * nl {
        for b in a + 1..2 * nl {
            if !(per_pair && a < nl && b == a + nl) {
                out.push((a, b));
            }
        }
    }
    out
}

/// `sdp-tight`: the rows of Proposition 1 with per-pair equalities λᵢwᵢ = 0 instead of (or
/// besides) the summed one, RLT products of pairs of rows from {λ ≥ 0, w ≥ 0} (all, or the
/// subset `parts.rlt_mask`), and the trust-box bounds with their products. Also returns,
/// for each product of [`rlt_pairs`], the index of its constraint in the emitted SDP. The
/// box and the order-2 blocks are over δ: with them the space must be
/// `Space::Original` (offset 0).
pub(crate) fn tight_relaxation(
    setup: &ProjectionSetup,
    space: Space<'_>,
    z: &[f64],
    parts: &TightParts<'_>,
) -> Result<(Relaxation, Vec<Option<usize>>), RelaxError> {
    let layout = Layout { dims: setup.dims, offset: 0 };
    debug_assert!(
        matches!(space, Space::Original(l) if l.offset == 0)
            || (parts.bounds.is_none() && parts.order2.is_none())
    );
    let nl = setup.dims.n_lambda;
    let mut pop = Pop::new(space.n(), space.objective(setup, z));
    let rows = tight_rows(setup, space);
    for r in &rows {
        pop = pop.inequality(r.to_polynomial());
    }
    if parts.summed && nl > 0 {
        let mut comp = Polynomial::zero();
        for i in 0..nl {
            comp = comp + rows[nl + i].to_polynomial() * rows[i].to_polynomial();
        }
        pop = pop.equality(comp);
    }
    if let Some((lo, hi, _)) = parts.bounds {
        for j in 0..layout.n() {
            pop = pop.bound(j, lo[j], hi[j]);
        }
    }
    let opts = RelaxOptions { order: 1, bound_products: true, ..RelaxOptions::default() };
    let mut relax = Relaxation::with_options(&pop, &opts)?;
    if parts.per_pair {
        for i in 0..nl {
            relax.add_affine_product(&rows[nl + i], &rows[i], 0.0, 0.0)?;
        }
    }
    let pairs = rlt_pairs(nl, parts.per_pair);
    let mut rlt_index = vec![None; pairs.len()];
    if parts.rlt {
        for (k, &(a, b)) in pairs.iter().enumerate() {
            if parts.rlt_mask.is_some_and(|m| !m.get(k).copied().unwrap_or(false)) {
                continue;
            }
            let at = relax.sdp().constraints.len();
            relax.add_affine_product(&rows[a], &rows[b], 0.0, f64::INFINITY)?;
            // At order 1 one product is one constraint, appended.
            if relax.sdp().constraints.len() == at + 1 {
                rlt_index[k] = Some(at);
            }
        }
    }
    // λᵢ(hiᵢ − λᵢ) ≥ 0 is already the bound product of the variable λᵢ (its box starts at
    // 0); wᵢ is not a variable, so its cap product is added here.
    if let Some((_, _, w_hi)) = parts.bounds {
        for i in 0..nl {
            let w = &rows[i];
            let cap = AffineForm::new(w_hi[i] - w.constant, neg(&w.coeffs));
            relax.add_affine_product(w, &cap, 0.0, f64::INFINITY)?;
        }
    }
    if let Some(max_clique) = parts.order2 {
        for i in 0..nl {
            let clique = order2_clique(setup, i);
            if clique.len() <= max_clique {
                let (lam, w) = (&rows[nl + i], &rows[i]);
                add_order2_block(&mut relax, lam, w, layout.lambda(i), &clique, !parts.per_pair)?;
            }
        }
    }
    Ok((relax, rlt_index))
}

fn neg(v: &[f64]) -> Vec<f64> {
    v.iter().map(|a| -a).collect()
}
