//! Order-k Lasserre (moment) relaxations of a [`Pop`], emitted as an inspectable [`SdpProblem`].
//!
//! Block 0 is the moment matrix X = M_k(y) over the degree-≤k monomial basis in graded
//! lexicographic order, so at order 1 X = [1 xᵀ; x xxᵀ] with the constant monomial first (the
//! convention of the report's Propositions 1 and 2). Each moment y_α is read from one
//! *canonical* entry of X (the first (a, b), a ≤ b, row by row, with m_a·m_b = α); every other
//! entry holding the same monomial is tied to it by an equality (order ≥ 2 only).
//!
//! A polynomial p maps to the linear functional L(p) = Σ_α p_α y_α = tr(A_p X) + p₀ with A_p
//! symmetric: p_α on a diagonal canonical entry, p_α/2 on both off-diagonal copies. Objective
//! constants stay in C (at (0, 0)), constraint constants move into the bounds, and X₀₀ = 1 is
//! the first constraint.

use std::collections::HashMap;

use crate::error::{RelaxError, check_finite};
use crate::monomial::Monomial;
use crate::polynomial::Polynomial;
use crate::pop::Pop;
use crate::sdp::{SdpConstraint, SdpProblem, SymMatrix};

/// Options of [`Relaxation::with_options`].
#[derive(Debug, Clone, PartialEq)]
pub struct RelaxOptions {
    /// Relaxation order k ≥ 1 (k = 1 is Shor's relaxation). Default 1.
    pub order: usize,
    /// Add (hiᵢ − xᵢ)(xᵢ − loᵢ) ≥ 0 for every variable with two finite bounds. Default true
    /// (it is what bounds the diagonal moments and so certifies the lower bound).
    pub bound_products: bool,
    /// Refuse to build a moment matrix larger than this side. Default 400.
    pub max_moment_size: usize,
}

impl Default for RelaxOptions {
    fn default() -> Self {
        Self { order: 1, bound_products: true, max_moment_size: 400 }
    }
}

/// An affine form c₀ + Σⱼ aⱼ xⱼ on the POP's variables (dense coefficients of length n).
#[derive(Debug, Clone, PartialEq)]
pub struct AffineForm {
    /// The constant c₀.
    pub constant: f64,
    /// The coefficients aⱼ (length n).
    pub coeffs: Vec<f64>,
}

impl AffineForm {
    /// c₀ + aᵀx.
    pub fn new(constant: f64, coeffs: Vec<f64>) -> Self {
        Self { constant, coeffs }
    }

    /// The variable xᵢ in n variables.
    pub fn var(n: usize, i: usize) -> Self {
        let mut coeffs = vec![0.0; n];
        coeffs[i] = 1.0;
        Self { constant: 0.0, coeffs }
    }

    /// Value at x.
    pub fn eval(&self, x: &[f64]) -> f64 {
        self.constant + self.coeffs.iter().zip(x).map(|(a, b)| a * b).sum::<f64>()
    }

    /// As a polynomial.
    pub fn to_polynomial(&self) -> Polynomial {
        Polynomial::affine(self.constant, &self.coeffs)
    }

    /// (c₀, a₁, …, a_n): the coefficient vector over the order-1 basis [1, x].
    fn lifted(&self) -> Vec<f64> {
        let mut v = Vec::with_capacity(self.coeffs.len() + 1);
        v.push(self.constant);
        v.extend_from_slice(&self.coeffs);
        v
    }
}

/// Where a constraint of the emitted SDP comes from.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum ConstraintOrigin {
    /// X₀₀ = 1.
    Normalization,
    /// `X[a][b] = X[c][d]`: two entries of the moment matrix hold the same monomial.
    Consistency {
        /// The monomial.
        monomial: Monomial,
    },
    /// L(g) ≥ 0 for a constraint g ≥ 0 whose localizing order is 0 (a scalar row).
    Inequality {
        /// Which constraint g.
        source: InequalitySource,
    },
    /// An entry of a localizing block tied to the moments: `X_g[a][b]` = L(g·m_a·m_b).
    Localizing {
        /// The PSD block of this localizing matrix.
        block: usize,
        /// Row and column in that block.
        entry: (usize, usize),
    },
    /// L(hⱼ·m) = 0 for an equality hⱼ = `equalities[index]` and a multiplier monomial m.
    Equality {
        /// Index into the POP's equalities.
        index: usize,
        /// The multiplier m.
        multiplier: Monomial,
    },
    /// `X_b[a][b']` = the moment of `monomial` held elsewhere (in block 0 or an earlier
    /// partial block): an entry of a block added by [`Relaxation::add_moment_block`].
    PartialMoment {
        /// The partial block.
        block: usize,
        /// Row and column in that block.
        entry: (usize, usize),
        /// The monomial m_a·m_b' of that entry.
        monomial: Monomial,
    },
    /// A user constraint added after construction (products of affine forms, rows).
    User {
        /// The value returned by the `add_*` call.
        index: usize,
    },
}

/// What a PSD block of the relaxation is.
#[derive(Debug, Clone, PartialEq)]
pub enum BlockKind {
    /// The moment matrix M_k(y).
    Moment,
    /// A moment matrix over a chosen monomial basis, added by
    /// [`Relaxation::add_moment_block`] (a partial higher-order block).
    PartialMoment {
        /// The basis m_0, …, m_{s−1}: entry (a, b) holds the moment of m_a·m_b.
        basis: Vec<Monomial>,
    },
    /// A localizing matrix of g ≥ 0 over a chosen monomial basis, added by
    /// [`Relaxation::add_localizing_block`]: entry (a, b) is L(g·m_a·m_b).
    PartialLocalizing {
        /// The polynomial g.
        g: Polynomial,
        /// The basis m_0, …, m_{s−1}.
        basis: Vec<Monomial>,
    },
    /// The localizing matrix M_{k−⌈deg g/2⌉}(g·y) of a constraint g ≥ 0.
    Localizing {
        /// Which constraint g (see [`InequalitySource`]).
        source: InequalitySource,
        /// The basis of the block (degree ≤ k − ⌈deg g/2⌉).
        basis: Vec<Monomial>,
    },
}

/// Which constraint g ≥ 0 a localizing matrix or scalar row belongs to.
#[derive(Debug, Clone, PartialEq)]
pub enum InequalitySource {
    /// `inequalities[j]` of the POP.
    Pop(usize),
    /// xᵢ − loᵢ ≥ 0.
    LowerBound(usize),
    /// hiᵢ − xᵢ ≥ 0.
    UpperBound(usize),
    /// (hiᵢ − xᵢ)(xᵢ − loᵢ) ≥ 0.
    BoundProduct(usize),
    /// gⱼ·g_l ≥ 0 from the POP's `products`.
    Product(usize, usize),
}

/// An order-k moment relaxation of a POP: the SDP, its bookkeeping and trace bounds.
#[derive(Debug, Clone)]
pub struct Relaxation {
    pop: Pop,
    order: usize,
    basis: Vec<Monomial>,
    canonical: HashMap<Monomial, (usize, usize)>,
    /// Moments that block 0 does not hold, at their canonical entry (block, a, b) in a
    /// partial block.
    extra: HashMap<Monomial, (usize, usize, usize)>,
    sdp: SdpProblem,
    origins: Vec<ConstraintOrigin>,
    block_kinds: Vec<BlockKind>,
    trace_bounds: Vec<Option<f64>>,
    n_user: usize,
    dropped_redundant: usize,
}

impl Relaxation {
    /// The order-`order` relaxation with default options.
    pub fn new(pop: &Pop, order: usize) -> Result<Self, RelaxError> {
        Self::with_options(pop, &RelaxOptions { order, ..RelaxOptions::default() })
    }

    /// Builds the relaxation.
    pub fn with_options(pop: &Pop, opts: &RelaxOptions) -> Result<Self, RelaxError> {
        pop.validate()?;
        let k = opts.order;
        if k == 0 {
            return Err(RelaxError::Parameter {
                field: "order".into(),
                value: 0.0,
                why: "the relaxation order must be at least 1",
            });
        }
        let size = basis_size(pop.n, k);
        if size > opts.max_moment_size {
            return Err(RelaxError::TooLarge { size, limit: opts.max_moment_size });
        }
        let basis = Monomial::basis(pop.n, k);
        let mut canonical = HashMap::new();
        let mut consistency = Vec::new();
        for a in 0..basis.len() {
            for b in a..basis.len() {
                let m = basis[a].mul(&basis[b]);
                match canonical.get(&m) {
                    None => {
                        canonical.insert(m, (a, b));
                    }
                    Some(&(c, d)) => consistency.push((m, (a, b), (c, d))),
                }
            }
        }
        let s = basis.len();
        let mut r = Relaxation {
            pop: pop.clone(),
            order: k,
            basis,
            canonical,
            extra: HashMap::new(),
            sdp: SdpProblem::new(vec![s], 0, 0),
            origins: Vec::new(),
            block_kinds: vec![BlockKind::Moment],
            trace_bounds: vec![None],
            n_user: 0,
            dropped_redundant: 0,
        };
        if pop.objective.degree() > 2 * k {
            return Err(RelaxError::DegreeTooHigh {
                field: "objective".into(),
                degree: pop.objective.degree(),
                order: k,
                max: 2 * k,
            });
        }
        // Objective: constants stay in C (at (0, 0)), as the report writes C.
        let c = r.functional(&pop.objective, true);
        r.sdp.c_blocks[0] = c.0;

        let mut norm = SdpConstraint::new(&r.sdp.blocks, 1.0, 1.0);
        norm.a_blocks[0].add_entry(0, 0, 1.0);
        r.push(norm, ConstraintOrigin::Normalization);

        for (m, (a, b), (c, d)) in consistency {
            let mut con = SdpConstraint::new(&r.sdp.blocks, 0.0, 0.0);
            con.a_blocks[0].add_entry(a, b, if a == b { 1.0 } else { 0.5 });
            con.a_blocks[0].add_entry(c, d, if c == d { -1.0 } else { -0.5 });
            r.push(con, ConstraintOrigin::Consistency { monomial: m });
        }

        // Inequalities: the POP's, then the bounds, then the redundant products.
        let mut ineqs: Vec<(Polynomial, InequalitySource, String)> = Vec::new();
        for (j, g) in pop.inequalities.iter().enumerate() {
            ineqs.push((g.clone(), InequalitySource::Pop(j), format!("inequalities[{j}]")));
        }
        let mut all_bounded = true;
        for i in 0..pop.n {
            let (lo, hi) = pop.bounds_of(i);
            let x = Polynomial::var(i as u16);
            if lo.is_finite() {
                ineqs.push((&x - lo, InequalitySource::LowerBound(i), format!("bounds[{i}]")));
            }
            if hi.is_finite() {
                ineqs.push((hi - &x, InequalitySource::UpperBound(i), format!("bounds[{i}]")));
            }
            if lo.is_finite() && hi.is_finite() && opts.bound_products {
                ineqs.push((
                    (hi - &x) * (&x - lo),
                    InequalitySource::BoundProduct(i),
                    format!("bounds[{i}]"),
                ));
            } else {
                all_bounded = false;
            }
        }
        for &(j, l) in &pop.products {
            let g = &pop.inequalities[j] * &pop.inequalities[l];
            ineqs.push((g, InequalitySource::Product(j, l), format!("products[({j}, {l})]")));
        }
        for (g, source, field) in ineqs {
            r.add_localizing(&g, source, &field)?;
        }

        // Equalities L(h·m) = 0. Products of several equalities with monomials are often
        // linearly dependent (e.g. x² = 1 times x² and times 1), and dependent rows make the
        // Schur complement singular, so rows that add nothing in moment space are dropped.
        let mut elim = MomentElimination::new();
        elim.add(&[(Monomial::one(), 1.0)], 1.0);
        for (j, h) in pop.equalities.iter().enumerate() {
            let d = h.degree();
            if d > 2 * k {
                return Err(RelaxError::DegreeTooHigh {
                    field: format!("equalities[{j}]"),
                    degree: d,
                    order: k,
                    max: 2 * k,
                });
            }
            for m in Monomial::basis(pop.n, 2 * k - d) {
                let hm = h.mul_monomial(&m);
                if !elim.add(hm.terms(), 0.0) {
                    r.dropped_redundant += 1;
                    continue;
                }
                let (a, c0) = r.functional(&hm, false);
                let mut con = SdpConstraint::new(&r.sdp.blocks, -c0, -c0);
                con.a_blocks[0] = a;
                r.push(con, ConstraintOrigin::Equality { index: j, multiplier: m });
            }
        }

        if all_bounded {
            r.compute_trace_bounds();
        }
        Ok(r)
    }

    /// The emitted SDP.
    pub fn sdp(&self) -> &SdpProblem {
        &self.sdp
    }

    /// The POP this relaxes.
    pub fn pop(&self) -> &Pop {
        &self.pop
    }

    /// The relaxation order k.
    pub fn order(&self) -> usize {
        self.order
    }

    /// The moment basis (degree ≤ k, graded lexicographic; index 0 is the constant).
    pub fn basis(&self) -> &[Monomial] {
        &self.basis
    }

    /// How many equality products L(h·m) = 0 were left out because they are linear
    /// combinations of earlier ones (consistent with them) in moment space.
    pub fn dropped_redundant(&self) -> usize {
        self.dropped_redundant
    }

    /// Where each SDP constraint comes from (same indexing as `sdp().constraints`).
    pub fn origins(&self) -> &[ConstraintOrigin] {
        &self.origins
    }

    /// What each PSD block is (block 0 is the moment matrix).
    pub fn block_kinds(&self) -> &[BlockKind] {
        &self.block_kinds
    }

    /// The canonical entry (a, b), a ≤ b, of block 0 that holds the moment of `m`.
    pub fn moment_entry(&self, m: &Monomial) -> Option<(usize, usize)> {
        self.canonical.get(m).copied()
    }

    /// Upper bounds T_b on tr(X_b) valid for every feasible point of the relaxation, one per
    /// block, derived from the variable bounds (None when some variable lacks two finite
    /// bounds or the bound products are off). They make [`crate::Certificate`]'s lower bound
    /// safe.
    pub fn trace_bounds(&self) -> &[Option<f64>] {
        &self.trace_bounds
    }

    /// L(p) as (A, p₀) with L(p) = tr(A X₀) + p₀; `p` must have degree ≤ 2k and use
    /// variables below n.
    pub fn linear_functional(&self, p: &Polynomial) -> Result<(SymMatrix, f64), RelaxError> {
        self.check_poly(p, "polynomial", false)?;
        Ok(self.functional(p, false))
    }

    /// Adds the scalar constraint `lower ≤ L(p) ≤ upper` (no localizing matrix) and returns
    /// its index among the user constraints. Monomials of degree above 2k are allowed when a
    /// block added by [`Self::add_moment_block`] holds their moment.
    pub fn add_polynomial_constraint(
        &mut self,
        p: &Polynomial,
        lower: f64,
        upper: f64,
    ) -> Result<usize, RelaxError> {
        self.check_poly(p, "polynomial", true)?;
        let in_block0 = p.terms().iter().all(|(m, _)| m.is_one() || self.canonical.contains_key(m));
        if in_block0 {
            let (a, c0) = self.functional(p, false);
            let mut con = SdpConstraint::new(&self.sdp.blocks, lower - c0, upper - c0);
            check_bounds(&con, "polynomial constraint")?;
            con.a_blocks[0] = a;
            return Ok(self.push_user(con));
        }
        let (a_blocks, c0) = self.functional_blocks(p);
        let mut con = SdpConstraint::new(&self.sdp.blocks, lower - c0, upper - c0);
        check_bounds(&con, "polynomial constraint")?;
        con.a_blocks = a_blocks;
        Ok(self.push_user(con))
    }

    /// L(p) on every block (block 0's part as [`Self::functional`] builds it, the moments
    /// of partial blocks as entries) and the constant; every monomial must be held.
    fn functional_blocks(&self, p: &Polynomial) -> (Vec<SymMatrix>, f64) {
        let (low, high): (Vec<_>, Vec<_>) = p
            .terms()
            .iter()
            .cloned()
            .partition(|(m, _)| m.is_one() || self.canonical.contains_key(m));
        let (a, c0) = self.functional(&Polynomial::from_terms(low), false);
        let mut blocks: Vec<SymMatrix> =
            self.sdp.blocks.iter().map(|&d| SymMatrix::zeros(d)).collect();
        blocks[0] = a;
        for (m, c) in high {
            // Callers have checked that a partial block holds every such monomial.
            if let Some(&(blk, i, j)) = self.extra.get(&m) {
                blocks[blk].add_entry(i, j, if i == j { c } else { 0.5 * c });
            }
        }
        (blocks, c0)
    }

    /// Adds a PSD localizing block of g ≥ 0 over a chosen monomial basis (a partial
    /// higher-order localizing matrix, e.g. of λᵢ ≥ 0 over [1, x_V]) and returns its block
    /// index. Entry (a, b) is tied to L(g·m_a·m_b) by an equality
    /// ([`ConstraintOrigin::Localizing`]), so every moment it uses must already be held by
    /// block 0 or a block of [`Self::add_moment_block`]. Valid wherever g ≥ 0 holds (at a
    /// point x the block is g(x)·m(x)m(x)ᵀ); its trace bound is `None`, as for partial
    /// moment blocks.
    ///
    /// Errors: a bad basis (as [`Self::add_moment_block`]), a non-finite coefficient or a
    /// variable index ≥ n in g, or a product g·m_a·m_b with a moment no block holds.
    pub fn add_localizing_block(
        &mut self,
        g: &Polynomial,
        basis: &[Monomial],
    ) -> Result<usize, RelaxError> {
        self.check_basis(basis)?;
        let s = basis.len();
        let mut products = Vec::with_capacity(s * (s + 1) / 2);
        for a in 0..s {
            for b in a..s {
                let gm = g.mul_monomial(&basis[a].mul(&basis[b]));
                self.check_poly(&gm, &format!("g·basis[{a}]·basis[{b}]"), true)?;
                products.push(((a, b), gm));
            }
        }
        let blk =
            self.new_block(s, BlockKind::PartialLocalizing { g: g.clone(), basis: basis.to_vec() });
        for ((a, b), gm) in products {
            let (am, c0) = self.functional_blocks(&gm);
            let mut con = SdpConstraint::new(&self.sdp.blocks, c0, c0);
            for (dst, src) in con.a_blocks.iter_mut().zip(am) {
                dst.entries = src.entries.into_iter().map(|(i, j, v)| (i, j, -v)).collect();
                dst.low_rank = src
                    .low_rank
                    .into_iter()
                    .map(|mut t| {
                        t.weight = -t.weight;
                        t
                    })
                    .collect();
            }
            con.a_blocks[blk].add_entry(a, b, if a == b { 1.0 } else { 0.5 });
            self.push(con, ConstraintOrigin::Localizing { block: blk, entry: (a, b) });
        }
        Ok(blk)
    }

    /// Appends a PSD block of side `s` (zero in C and in every existing constraint).
    fn new_block(&mut self, s: usize, kind: BlockKind) -> usize {
        let blk = self.sdp.blocks.len();
        self.sdp.blocks.push(s);
        self.sdp.c_blocks.push(SymMatrix::zeros(s));
        for con in &mut self.sdp.constraints {
            con.a_blocks.push(SymMatrix::zeros(s));
        }
        self.block_kinds.push(kind);
        self.trace_bounds.push(None);
        blk
    }

    /// A basis of a partial block: non-empty, at most 400 monomials, distinct, variables
    /// below n.
    fn check_basis(&self, basis: &[Monomial]) -> Result<(), RelaxError> {
        let n = self.pop.n;
        let limit = RelaxOptions::default().max_moment_size;
        if basis.is_empty() {
            return Err(RelaxError::Shape {
                field: "basis".into(),
                expected: "at least one monomial".into(),
                found: "an empty basis".into(),
            });
        }
        if basis.len() > limit {
            return Err(RelaxError::TooLarge { size: basis.len(), limit });
        }
        let mut seen = HashMap::new();
        for (k, m) in basis.iter().enumerate() {
            if m.n_vars_used() > n {
                return Err(RelaxError::VariableOutOfRange {
                    field: format!("basis[{k}]"),
                    var: m.n_vars_used() - 1,
                    n,
                });
            }
            if let Some(first) = seen.insert(m.clone(), k) {
                return Err(RelaxError::Shape {
                    field: format!("basis[{k}]"),
                    expected: "distinct monomials".into(),
                    found: format!("a repeat of basis[{first}] = {m}"),
                });
            }
        }
        Ok(())
    }

    /// Adds a PSD moment block over a chosen monomial basis m_0, …, m_{s−1} (a *partial*
    /// higher-order relaxation: e.g. [1, x_V, x_i·x_V] for a small variable set V) and
    /// returns its block index.
    ///
    /// Entry (a, b) of the new block X_b is the moment y(m_a·m_b). Moments that block 0 or an
    /// earlier partial block already holds are tied to it by an equality
    /// ([`ConstraintOrigin::PartialMoment`]); the others become new moments whose canonical
    /// entry is the first (a, b), a ≤ b, of this block, and later constraints
    /// ([`Self::add_polynomial_constraint`]) may use them. The block is valid for every
    /// relaxation (at a point x, X_b = m(x)m(x)ᵀ ⪰ 0), so it only tightens. Its trace bound is
    /// `None`: the variable bounds do not bound moments above degree 2k, so a caller that
    /// wants a safe bound must supply its own (e.g. Σ_a ∏ Bⱼ^{2αⱼ} over a box it knows).
    ///
    /// Errors: an empty basis, a variable index ≥ n, a repeated monomial, or a side above
    /// [`RelaxOptions::max_moment_size`]'s default (400).
    pub fn add_moment_block(&mut self, basis: &[Monomial]) -> Result<usize, RelaxError> {
        self.check_basis(basis)?;
        let s = basis.len();
        let blk = self.new_block(s, BlockKind::PartialMoment { basis: basis.to_vec() });
        let half = |a: usize, b: usize| if a == b { 1.0 } else { 0.5 };
        for a in 0..s {
            for b in a..s {
                let m = basis[a].mul(&basis[b]);
                let held = if let Some(&(i, j)) = self.canonical.get(&m) {
                    Some((0, i, j))
                } else {
                    self.extra.get(&m).copied()
                };
                match held {
                    None => {
                        self.extra.insert(m, (blk, a, b));
                    }
                    Some((ob, i, j)) => {
                        let mut con = SdpConstraint::new(&self.sdp.blocks, 0.0, 0.0);
                        con.a_blocks[blk].add_entry(a, b, half(a, b));
                        con.a_blocks[ob].add_entry(i, j, -half(i, j));
                        self.push(
                            con,
                            ConstraintOrigin::PartialMoment {
                                block: blk,
                                entry: (a, b),
                                monomial: m,
                            },
                        );
                    }
                }
            }
        }
        Ok(blk)
    }

    /// Where the moment of `m` is read: `(block, a, b)`, block 0 for the moment matrix or a
    /// block added by [`Self::add_moment_block`]; `None` if no block holds it.
    pub fn moment_location(&self, m: &Monomial) -> Option<(usize, usize, usize)> {
        self.canonical.get(m).map(|&(a, b)| (0, a, b)).or_else(|| self.extra.get(m).copied())
    }

    /// Adds `lower ≤ L(a(x)) ≤ upper` for an affine form (a linear row) and returns its
    /// user index.
    pub fn add_affine_row(
        &mut self,
        a: &AffineForm,
        lower: f64,
        upper: f64,
    ) -> Result<usize, RelaxError> {
        self.check_affine(a, "affine row")?;
        if self.order == 1 {
            let mut con =
                SdpConstraint::new(&self.sdp.blocks, lower - a.constant, upper - a.constant);
            check_bounds(&con, "affine row")?;
            let mut e0 = vec![0.0; self.pop.n + 1];
            e0[0] = 1.0;
            // ½(e₀ãᵀ + ãe₀ᵀ) − c₀e₀e₀ᵀ: the same matrix as the row's canonical entries, but
            // built on the lifted vector ã so the solver can share it with products.
            con.a_blocks[0].add_outer(1.0, e0.clone(), a.lifted());
            if a.constant != 0.0 {
                con.a_blocks[0].add_entry(0, 0, -a.constant);
            }
            Ok(self.push_user(con))
        } else {
            self.add_polynomial_constraint(&a.to_polynomial(), lower, upper)
        }
    }

    /// Adds `lower ≤ L(a(x)·b(x)) ≤ upper` for two affine forms (e.g. a complementarity
    /// equality λᵢ·wᵢ = 0 with lower = upper = 0, or an RLT product ≥ 0) and returns its user
    /// index. At order 1 the matrix is stored as ½(ãb̃ᵀ + b̃ãᵀ) − a₀b₀e₀e₀ᵀ, which the native
    /// solver handles at the cost of a rank-2 term.
    pub fn add_affine_product(
        &mut self,
        a: &AffineForm,
        b: &AffineForm,
        lower: f64,
        upper: f64,
    ) -> Result<usize, RelaxError> {
        self.add_product_sum(&[(a.clone(), b.clone())], lower, upper)
    }

    /// Adds `lower ≤ L(Σ_k a_k(x)·b_k(x)) ≤ upper` (e.g. the report's summed complementarity
    /// λᵀ(Eδˣ + Fδ^λ + Hδᵘ + c) = 0) and returns its user index.
    pub fn add_product_sum(
        &mut self,
        pairs: &[(AffineForm, AffineForm)],
        lower: f64,
        upper: f64,
    ) -> Result<usize, RelaxError> {
        for (a, b) in pairs {
            self.check_affine(a, "product factor")?;
            self.check_affine(b, "product factor")?;
        }
        if self.order == 1 {
            let c0: f64 = pairs.iter().map(|(a, b)| a.constant * b.constant).sum();
            let mut con = SdpConstraint::new(&self.sdp.blocks, lower - c0, upper - c0);
            check_bounds(&con, "product constraint")?;
            for (a, b) in pairs {
                con.a_blocks[0].add_outer(1.0, a.lifted(), b.lifted());
            }
            if c0 != 0.0 {
                con.a_blocks[0].add_entry(0, 0, -c0);
            }
            Ok(self.push_user(con))
        } else {
            let mut p = Polynomial::zero();
            for (a, b) in pairs {
                p = p + a.to_polynomial() * b.to_polynomial();
            }
            self.add_polynomial_constraint(&p, lower, upper)
        }
    }

    fn check_affine(&self, a: &AffineForm, what: &str) -> Result<(), RelaxError> {
        if a.coeffs.len() != self.pop.n {
            return Err(RelaxError::Shape {
                field: format!("{what}.coeffs"),
                expected: format!("length n = {}", self.pop.n),
                found: format!("length {}", a.coeffs.len()),
            });
        }
        check_finite(|| format!("{what}.constant"), a.constant)?;
        for (j, &v) in a.coeffs.iter().enumerate() {
            check_finite(|| format!("{what}.coeffs[{j}]"), v)?;
        }
        Ok(())
    }

    /// With `allow_extra`, monomials above degree 2k pass when a partial block holds them.
    fn check_poly(&self, p: &Polynomial, what: &str, allow_extra: bool) -> Result<(), RelaxError> {
        for (k, (m, c)) in p.terms().iter().enumerate() {
            check_finite(|| format!("{what}, term {k}, c"), *c)?;
            if m.n_vars_used() > self.pop.n {
                return Err(RelaxError::VariableOutOfRange {
                    field: format!("{what}, term {k}"),
                    var: m.n_vars_used() - 1,
                    n: self.pop.n,
                });
            }
        }
        let k2 = 2 * self.order;
        let held = |m: &Monomial| m.degree() <= k2 || (allow_extra && self.extra.contains_key(m));
        if let Some((k, (m, _))) = p.terms().iter().enumerate().find(|(_, (m, _))| !held(m)) {
            return Err(RelaxError::DegreeTooHigh {
                field: if allow_extra {
                    format!("{what}, term {k} ({m}: no partial moment block holds it)")
                } else {
                    what.into()
                },
                degree: m.degree(),
                order: self.order,
                max: k2,
            });
        }
        Ok(())
    }

    fn push(&mut self, con: SdpConstraint, origin: ConstraintOrigin) {
        self.sdp.constraints.push(con);
        self.origins.push(origin);
    }

    fn push_user(&mut self, con: SdpConstraint) -> usize {
        let index = self.n_user;
        self.n_user += 1;
        self.push(con, ConstraintOrigin::User { index });
        index
    }

    /// The matrix of L(p) on block 0 (degree ≤ 2k assumed) and the constant term; with
    /// `keep_constant` the constant goes to entry (0, 0) instead and 0 is returned.
    ///
    /// Canonical entries in row 0 are gathered into one term ½(e₀vᵀ + ve₀ᵀ) so that the
    /// native solver sees a rank-2 matrix instead of many sparse entries.
    fn functional(&self, p: &Polynomial, keep_constant: bool) -> (SymMatrix, f64) {
        let s = self.basis.len();
        let mut a = SymMatrix::zeros(s);
        let mut v = vec![0.0; s];
        let mut row0 = false;
        let mut c0 = 0.0;
        for (m, c) in p.terms() {
            if m.is_one() && !keep_constant {
                c0 += c;
                continue;
            }
            let (i, j) = self.canonical[m];
            if i == 0 && j > 0 {
                v[j] += c;
                row0 = true;
            } else if i == j {
                a.add_entry(i, i, *c);
            } else {
                a.add_entry(i, j, 0.5 * c);
            }
        }
        if row0 {
            let mut e0 = vec![0.0; s];
            e0[0] = 1.0;
            a.add_outer(1.0, e0, v);
        }
        (a, c0)
    }

    fn add_localizing(
        &mut self,
        g: &Polynomial,
        source: InequalitySource,
        field: &str,
    ) -> Result<(), RelaxError> {
        let d = g.degree();
        let half = d.div_ceil(2);
        if half > self.order {
            return Err(RelaxError::DegreeTooHigh {
                field: field.into(),
                degree: d,
                order: self.order,
                max: 2 * self.order,
            });
        }
        let kg = self.order - half;
        if kg == 0 {
            let (a, c0) = self.functional(g, false);
            let mut con = SdpConstraint::new(&self.sdp.blocks, -c0, f64::INFINITY);
            con.a_blocks[0] = a;
            self.push(con, ConstraintOrigin::Inequality { source });
            return Ok(());
        }
        // A new PSD block X_g over the degree-≤kg basis, tied entrywise to the moments.
        let lb = Monomial::basis(self.pop.n, kg);
        let sg = lb.len();
        let blk = self.sdp.blocks.len();
        self.sdp.blocks.push(sg);
        self.sdp.c_blocks.push(SymMatrix::zeros(sg));
        for con in &mut self.sdp.constraints {
            con.a_blocks.push(SymMatrix::zeros(sg));
        }
        self.block_kinds.push(BlockKind::Localizing { source, basis: lb.clone() });
        self.trace_bounds.push(None);
        for a in 0..sg {
            for b in a..sg {
                let gm = g.mul_monomial(&lb[a].mul(&lb[b]));
                let (am, c0) = self.functional(&gm, false);
                let mut con = SdpConstraint::new(&self.sdp.blocks, c0, c0);
                con.a_blocks[blk].add_entry(a, b, if a == b { 1.0 } else { 0.5 });
                let mut neg = am;
                for e in &mut neg.entries {
                    e.2 = -e.2;
                }
                for t in &mut neg.low_rank {
                    t.weight = -t.weight;
                }
                con.a_blocks[0] = neg;
                self.push(con, ConstraintOrigin::Localizing { block: blk, entry: (a, b) });
            }
        }
        Ok(())
    }

    /// T₀ = Σ_{m ∈ basis} ∏ Bᵢ^{2αᵢ} with Bᵢ = max(|loᵢ|, |hiᵢ|); for a localizing block of g,
    /// T_g = Σ_a Σ_γ |g_γ| B^{γ + 2α_a}. Valid because the bound rows and products imply
    /// L((Bᵢ² − xᵢ²)m²) ≥ 0 for deg m ≤ k − 1 and so L(m²) ≤ B^{2α} by induction, and
    /// |L(x^β)| ≤ B^β by Cauchy–Schwarz on the moment matrix.
    fn compute_trace_bounds(&mut self) {
        let bmax: Vec<f64> = (0..self.pop.n)
            .map(|i| {
                let (lo, hi) = self.pop.bounds_of(i);
                lo.abs().max(hi.abs())
            })
            .collect();
        let pow = |m: &Monomial| -> f64 { m.vars().iter().map(|&v| bmax[v as usize]).product() };
        self.trace_bounds[0] = Some(self.basis.iter().map(|m| pow(m) * pow(m)).sum());
        for (blk, kind) in self.block_kinds.iter().enumerate().skip(1) {
            if let BlockKind::Localizing { source, basis } = kind {
                let g = self.source_poly(source);
                let t: f64 = basis
                    .iter()
                    .map(|m| {
                        g.terms()
                            .iter()
                            .map(|(gm, c)| c.abs() * pow(gm) * pow(m) * pow(m))
                            .sum::<f64>()
                    })
                    .sum();
                self.trace_bounds[blk] = Some(t);
            }
        }
    }

    fn source_poly(&self, source: &InequalitySource) -> Polynomial {
        let var = |i: usize| Polynomial::var(i as u16);
        match *source {
            InequalitySource::Pop(j) => self.pop.inequalities[j].clone(),
            InequalitySource::LowerBound(i) => var(i) - self.pop.bounds_of(i).0,
            InequalitySource::UpperBound(i) => self.pop.bounds_of(i).1 - var(i),
            InequalitySource::BoundProduct(i) => {
                let (lo, hi) = self.pop.bounds_of(i);
                (hi - var(i)) * (var(i) - lo)
            }
            InequalitySource::Product(j, l) => {
                &self.pop.inequalities[j] * &self.pop.inequalities[l]
            }
        }
    }
}

/// Incremental Gaussian elimination of linear equations Σ_α c_α y_α = rhs over moments.
struct MomentElimination {
    index: HashMap<Monomial, usize>,
    /// Reduced rows: (pivot column, dense coefficients, rhs), pivot coefficient 1.
    rows: Vec<(usize, Vec<f64>, f64)>,
}

impl MomentElimination {
    fn new() -> Self {
        Self { index: HashMap::new(), rows: Vec::new() }
    }

    /// Adds the equation; false if it is a consistent combination of the earlier ones.
    fn add(&mut self, terms: &[(Monomial, f64)], rhs: f64) -> bool {
        for (m, _) in terms {
            let next = self.index.len();
            self.index.entry(m.clone()).or_insert(next);
        }
        let n = self.index.len();
        let mut v = vec![0.0; n];
        for (m, c) in terms {
            v[self.index[m]] += c;
        }
        let scale = v.iter().fold(0.0_f64, |a, x| a.max(x.abs()));
        if scale == 0.0 {
            return rhs != 0.0;
        }
        let mut b = rhs;
        for (p, row, rb) in &self.rows {
            let f = v[*p];
            if f != 0.0 {
                for (k, rv) in row.iter().enumerate() {
                    v[k] -= f * rv;
                }
                b -= f * rb;
            }
        }
        let (piv, big) = v
            .iter()
            .enumerate()
            .fold((0, 0.0_f64), |a, (k, x)| if x.abs() > a.1 { (k, x.abs()) } else { a });
        if big <= 1e-10 * scale {
            // Dependent: drop it only if consistent, so that an infeasible system stays
            // visible to the solver.
            return b.abs() > 1e-9 * (1.0 + rhs.abs());
        }
        let pv = v[piv];
        for x in &mut v {
            *x /= pv;
        }
        b /= pv;
        // Keep the stored rows reduced in the new pivot column.
        for (_, row, rb) in &mut self.rows {
            if row.len() < n {
                row.resize(n, 0.0);
            }
            let f = row[piv];
            if f != 0.0 {
                for (k, x) in v.iter().enumerate() {
                    row[k] -= f * x;
                }
                *rb -= f * b;
            }
        }
        self.rows.push((piv, v, b));
        true
    }
}

fn check_bounds(con: &SdpConstraint, what: &str) -> Result<(), RelaxError> {
    if con.lower.is_nan()
        || con.upper.is_nan()
        || con.lower == f64::INFINITY
        || con.upper == f64::NEG_INFINITY
    {
        return Err(RelaxError::NonFinite { field: format!("{what} bounds"), value: f64::NAN });
    }
    if con.lower > con.upper {
        return Err(RelaxError::EmptyRange {
            field: what.into(),
            lower: con.lower,
            upper: con.upper,
        });
    }
    Ok(())
}

/// C(n + k, k), saturating.
fn basis_size(n: usize, k: usize) -> usize {
    let mut s: usize = 1;
    for i in 1..=k {
        match s.checked_mul(n + i) {
            Some(v) => s = v / i,
            None => return usize::MAX,
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{NativeIpm, SdpSolver, SdpStatus};

    /// min x₀x₁ + x₁x₂ + x₀x₂ over x ∈ {±1}³ (a MaxCut triangle): the optimum is −1, Shor's
    /// order-1 bound is −3/2 and the full order-2 relaxation is exact.
    fn triangle() -> Pop {
        let x = |i: u16| Polynomial::var(i);
        let f = &x(0) * &x(1) + &x(1) * &x(2) + &x(0) * &x(2);
        let mut pop = Pop::new(3, f);
        for i in 0..3 {
            pop = pop.equality(&x(i) * &x(i) - 1.0);
        }
        pop
    }

    /// The order-1 relaxation plus one partial block over `basis` and the multiplied
    /// equalities L((xᵢ² − 1)·m) = 0 for every m with m·xᵢ² held by a block.
    fn partial(basis: &[Monomial]) -> Relaxation {
        let pop = triangle();
        let mut r = Relaxation::new(&pop, 1).expect("order 1");
        r.add_moment_block(basis).expect("block");
        let mut mults: Vec<Monomial> =
            basis.iter().flat_map(|a| basis.iter().map(move |b| a.mul(b))).collect();
        mults.sort();
        mults.dedup();
        for h in &pop.equalities {
            for m in mults.iter().filter(|m| !m.is_one()) {
                let hm = h.mul_monomial(m);
                if hm.terms().iter().all(|(t, _)| r.moment_location(t).is_some()) {
                    r.add_polynomial_constraint(&hm, 0.0, 0.0).expect("equality");
                }
            }
        }
        r
    }

    fn value(r: &Relaxation) -> f64 {
        let sol = NativeIpm::default().solve(r.sdp()).expect("solve");
        assert_eq!(sol.status, SdpStatus::Optimal);
        sol.primal_objective
    }

    #[test]
    fn full_partial_block_reproduces_order_two() {
        let order1 = value(&Relaxation::new(&triangle(), 1).expect("order 1"));
        let order2 = value(&Relaxation::new(&triangle(), 2).expect("order 2"));
        assert!((order1 + 1.5).abs() < 1e-6, "Shor {order1}");
        assert!((order2 + 1.0).abs() < 1e-6, "order 2 {order2}");
        let r = partial(&Monomial::basis(3, 2));
        assert_eq!(r.sdp().blocks, vec![4, 10]);
        assert!(matches!(r.block_kinds()[1], BlockKind::PartialMoment { .. }));
        assert_eq!(r.trace_bounds()[1], None);
        let p = value(&r);
        assert!((p - order2).abs() < 1e-6, "partial {p} vs order 2 {order2}");
    }

    #[test]
    fn smaller_blocks_lie_between_the_orders_and_tie_to_block_zero() {
        // [1, x, x₀x₁]: a proper subset of the order-2 basis.
        let one = Monomial::one();
        let v = |i: u16| Monomial::var(i);
        let basis = vec![one, v(0), v(1), v(2), Monomial::from_vars(vec![0, 1])];
        let r = partial(&basis);
        let sol = NativeIpm::default().solve(r.sdp()).expect("solve");
        assert_eq!(sol.status, SdpStatus::Optimal);
        let p = sol.primal_objective;
        assert!((-1.5 - 1e-6..=-1.0 + 1e-6).contains(&p), "partial value {p}");
        // Every entry of the partial block equals the moment that block 0 holds.
        let (x0, xb) = (&sol.x_blocks[0], &sol.x_blocks[1]);
        for a in 0..basis.len() {
            for b in 0..basis.len() {
                let m = basis[a].mul(&basis[b]);
                if let Some((0, i, j)) = r.moment_location(&m) {
                    assert!((xb[(a, b)] - x0[(i, j)]).abs() < 1e-6, "entry ({a}, {b}) = {m}");
                }
            }
        }
        // The degree-3 moment x₀²x₁ lives in the new block.
        let m = Monomial::from_vars(vec![0, 0, 1]);
        assert!(matches!(r.moment_location(&m), Some((1, _, _))));
    }

    /// A moment block over the degree-2 basis plus one localizing block per inequality over
    /// the degree-1 basis is the order-2 relaxation, built by hand.
    #[test]
    fn partial_localizing_blocks_reproduce_order_two() {
        let x = |i: u16| Polynomial::var(i);
        let f = &x(0) * &x(1) + x(0) - &x(1) * &x(1);
        let pop = Pop::new(2, f)
            .inequality(x(0) - &x(1) * &x(1))
            .inequality(1.0 - x(0))
            .inequality(x(1) + 0.5);
        let full = value(&Relaxation::new(&pop, 2).expect("order 2"));
        let mut r = Relaxation::new(&pop, 1).expect("order 1");
        r.add_moment_block(&Monomial::basis(2, 2)).expect("moment block");
        for g in &pop.inequalities {
            let blk = r.add_localizing_block(g, &Monomial::basis(2, 1)).expect("localizing");
            assert!(matches!(r.block_kinds()[blk], BlockKind::PartialLocalizing { .. }));
        }
        let sol = NativeIpm::default().solve(r.sdp()).expect("solve");
        assert_eq!(sol.status, SdpStatus::Optimal);
        assert!((sol.primal_objective - full).abs() < 1e-6, "{} vs {full}", sol.primal_objective);
        // Entry (a, b) of the first localizing block is L(g·m_a·m_b) read off the moments.
        let g = &pop.inequalities[0];
        let lb = Monomial::basis(2, 1);
        let moment = |m: &Monomial| {
            let (blk, i, j) = r.moment_location(m).expect("held");
            sol.x_blocks[blk][(i, j)]
        };
        for a in 0..lb.len() {
            for b in 0..lb.len() {
                let gm = g.mul_monomial(&lb[a].mul(&lb[b]));
                let l: f64 = gm
                    .terms()
                    .iter()
                    .map(|(m, c)| if m.is_one() { *c } else { c * moment(m) })
                    .sum();
                assert!((sol.x_blocks[2][(a, b)] - l).abs() < 1e-6, "entry ({a}, {b})");
            }
        }
        // A product with a moment nobody holds is refused.
        let e = r.add_localizing_block(&x(0), &Monomial::basis(2, 2)).unwrap_err();
        assert!(matches!(e, RelaxError::DegreeTooHigh { degree: 5, .. }), "{e}");
    }

    #[test]
    fn partial_blocks_share_moments_and_reject_bad_bases() {
        let pop = triangle();
        let mut r = Relaxation::new(&pop, 1).expect("order 1");
        let cube = Monomial::from_vars(vec![0, 1, 2]);
        let b1 = [Monomial::one(), Monomial::var(0), Monomial::from_vars(vec![1, 2])];
        let b2 = [Monomial::one(), Monomial::var(1), Monomial::from_vars(vec![0, 2])];
        assert_eq!(r.add_moment_block(&b1).expect("first"), 1);
        let before = r.sdp().constraints.len();
        assert_eq!(r.add_moment_block(&b2).expect("second"), 2);
        // x₀x₁x₂ is held by block 1, so block 2's copy is tied to it.
        assert!(matches!(r.moment_location(&cube), Some((1, _, _))));
        assert!(r.origins()[before..].iter().any(|o| matches!(
            o,
            ConstraintOrigin::PartialMoment { block: 2, monomial, .. } if *monomial == cube
        )));
        assert!(r.sdp().constraints.iter().all(|c| c.a_blocks.len() == 3));
        r.sdp().validate().expect("valid SDP");
        // A degree-6 term nobody holds is refused, naming the term.
        let x = Polynomial::var(0);
        let e = r.add_polynomial_constraint(&x.pow(6), 0.0, 0.0).unwrap_err();
        assert!(matches!(e, RelaxError::DegreeTooHigh { degree: 6, .. }), "{e}");
        // linear_functional stays on block 0.
        assert!(r.linear_functional(&Polynomial::monomial(1.0, cube)).is_err());
        let e = r.add_moment_block(&[]).unwrap_err();
        assert!(matches!(e, RelaxError::Shape { .. }));
        let e = r.add_moment_block(&[Monomial::var(0), Monomial::var(0)]).unwrap_err();
        assert!(matches!(e, RelaxError::Shape { ref field, .. } if field == "basis[1]"), "{e}");
        let e = r.add_moment_block(&[Monomial::var(7)]).unwrap_err();
        assert!(matches!(e, RelaxError::VariableOutOfRange { var: 7, n: 3, .. }), "{e}");
    }
}
