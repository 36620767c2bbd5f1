//! Chordal decomposition of the PSD blocks of an [`SdpProblem`] (Fukuda, Kojima, Murota and
//! Nakata's conversion; the version of Vandenberghe and Andersen, *Chordal graphs and
//! semidefinite optimization*, 2015, §10).
//!
//! An entry X_ij that appears in no C_b and no A_i (off the *aggregate sparsity pattern*)
//! only has to exist, not to take a particular value: X ⪰ 0 with the pattern's entries
//! prescribed is feasible exactly when every clique block X_KK of a chordal extension of the
//! pattern is PSD (Grone et al. 1984). So one n×n block becomes one block per clique K, tied
//! by equalities where cliques overlap, and an optimal X is recovered by the max-determinant
//! completion along a clique tree.
//!
//! On the MIQP-based SDP of the C3 projection (the report's Proposition 2) the s variables
//! only meet the constant monomial (the rows Msᵢ − wᵢ ≥ 0, M(1 − sᵢ) − λᵢ ≥ 0, sᵢ² − sᵢ = 0
//! read first moments and the diagonal), so the side-35 block splits into the moment block of
//! [1, δ] and one of [1, s].
//!
//! The chordal extension is the elimination graph of a minimum-degree ordering; clique-tree
//! neighbours are merged while that lowers an estimate of the interior-point cost (Σ|K|³ plus
//! a per-block overhead, the rule of COSMO and Clarabel with an overhead term).

use std::collections::HashMap;

use faer::{Mat, Side};

use crate::error::RelaxError;
use crate::sdp::{SdpConstraint, SdpProblem, SymMatrix, SymOuter};
use crate::solver::{SdpSolution, SdpSolver};

/// Options of [`Chordal::with_options`].
#[derive(Debug, Clone, PartialEq)]
pub struct ChordalOptions {
    /// Cost of one more PSD block in the units of the merge rule's |K|³: clique-tree
    /// neighbours K₁, K₂ are merged while |K₁|³ + |K₂|³ + `block_overhead` > |K₁ ∪ K₂|³.
    /// 0 is the plain cubic rule; the default, [`DEFAULT_BLOCK_OVERHEAD`], also pays for the
    /// fixed costs of the native method's per-block kernels.
    pub block_overhead: f64,
}

/// Default [`ChordalOptions::block_overhead`]. On the C3 MIQP-based projection SDP
/// (blocks [1, δ] of side 17 and ten [1, sᵢ] of side 2 on pivoting) 0, 100 and 400 gave
/// 2.54, 2.41 and 2.50 ms per public projection (blocks 17 + 10×2, 17 + 5 + 5 + 3,
/// 17 + 7 + 5), and 1000 (17 + 11) 2.83 ms with more iterations.
pub const DEFAULT_BLOCK_OVERHEAD: f64 = 100.0;

impl Default for ChordalOptions {
    fn default() -> Self {
        Self { block_overhead: DEFAULT_BLOCK_OVERHEAD }
    }
}

/// How one original PSD block is split.
#[derive(Debug, Clone)]
struct BlockSplit {
    /// Side of the original block.
    n: usize,
    /// The cliques (sorted vertex lists) in clique-tree order: root first, every clique after
    /// its parent.
    cliques: Vec<Vec<usize>>,
    /// Index of clique 0's block in the decomposed problem (the others follow).
    first: usize,
    /// Position of vertex v in clique k: `pos[k][v]`.
    pos: Vec<Vec<Option<usize>>>,
    /// The first clique (in tree order) holding both i and j, for i ≤ j.
    owner: HashMap<(usize, usize), usize>,
}

impl BlockSplit {
    /// The clique that holds every vertex of `verts`, the owner's if possible.
    fn clique_of(&self, verts: &[usize]) -> Option<usize> {
        (0..self.cliques.len()).find(|&k| verts.iter().all(|&v| self.pos[k][v].is_some()))
    }
}

/// The chordal decomposition of an SDP: the decomposed problem and what recovers a solution
/// of the original one. Built by [`Chordal::new`]; blocks whose pattern is (after the
/// extension) dense are kept whole.
#[derive(Debug, Clone)]
pub struct Chordal {
    /// Per original block: `None` when kept whole (then its index in the decomposed problem).
    splits: Vec<Result<BlockSplit, usize>>,
    n_constraints: usize,
    decomposed: SdpProblem,
}

fn support(v: &[f64]) -> Vec<usize> {
    (0..v.len()).filter(|&i| v[i] != 0.0).collect()
}

/// Maximal cliques of a chordal extension of the pattern `adj` (minimum-degree elimination).
fn elimination_cliques(mut adj: Vec<Vec<bool>>) -> Vec<Vec<usize>> {
    let n = adj.len();
    let mut alive = vec![true; n];
    let mut cliques: Vec<Vec<usize>> = Vec::with_capacity(n);
    for _ in 0..n {
        let degree = |v: usize| (0..n).filter(|&u| u != v && alive[u] && adj[v][u]).count();
        let Some(v) = (0..n).filter(|&v| alive[v]).min_by_key(|&v| (degree(v), v)) else {
            break;
        };
        let nb: Vec<usize> = (0..n).filter(|&u| u != v && alive[u] && adj[v][u]).collect();
        for &a in &nb {
            for &b in &nb {
                adj[a][b] = true;
            }
        }
        let mut k = nb;
        k.push(v);
        k.sort_unstable();
        cliques.push(k);
        alive[v] = false;
    }
    maximal(cliques)
}

/// The cliques not contained in another one (duplicates kept once).
fn maximal(mut cliques: Vec<Vec<usize>>) -> Vec<Vec<usize>> {
    cliques.sort_by_key(|k| std::cmp::Reverse(k.len()));
    let mut out: Vec<Vec<usize>> = Vec::new();
    for k in cliques {
        if !out.iter().any(|big| k.iter().all(|v| big.binary_search(v).is_ok())) {
            out.push(k);
        }
    }
    out
}

fn intersection(a: &[usize], b: &[usize]) -> usize {
    a.iter().filter(|v| b.binary_search(v).is_ok()).count()
}

fn union(a: &[usize], b: &[usize]) -> Vec<usize> {
    let mut u: Vec<usize> = a.iter().chain(b).copied().collect();
    u.sort_unstable();
    u.dedup();
    u
}

/// A clique tree: maximum-weight spanning tree of the clique graph (weights |Kₐ ∩ K_b|),
/// rooted at the largest clique; returns the cliques in BFS order and their parents.
fn clique_tree(cliques: Vec<Vec<usize>>) -> (Vec<Vec<usize>>, Vec<Option<usize>>) {
    let k = cliques.len();
    if k == 0 {
        return (cliques, Vec::new());
    }
    let root = (0..k).max_by_key(|&i| (cliques[i].len(), std::cmp::Reverse(i))).unwrap_or(0);
    let mut in_tree = vec![false; k];
    let mut parent = vec![None; k];
    let mut best: Vec<(usize, Option<usize>)> = vec![(0, None); k];
    let mut order = Vec::with_capacity(k);
    let mut next = Some(root);
    while let Some(c) = next {
        in_tree[c] = true;
        order.push(c);
        for j in 0..k {
            if !in_tree[j] {
                let w = intersection(&cliques[c], &cliques[j]);
                if best[j].1.is_none() || w > best[j].0 {
                    best[j] = (w, Some(c));
                }
            }
        }
        next = (0..k).filter(|&j| !in_tree[j]).max_by_key(|&j| (best[j].0, std::cmp::Reverse(j)));
        if let Some(j) = next {
            parent[j] = best[j].1;
        }
    }
    // Prim adds a clique after its parent, so `order` already lists parents first.
    let index: HashMap<usize, usize> = order.iter().enumerate().map(|(i, &c)| (c, i)).collect();
    let parents = order.iter().map(|&c| parent[c].map(|p| index[&p])).collect();
    let cliques = order.iter().map(|&c| cliques[c].clone()).collect();
    (cliques, parents)
}

/// Whether every clique meets the union of the earlier ones inside its parent (the running
/// intersection property the completion relies on).
fn running_intersection(cliques: &[Vec<usize>], parent: &[Option<usize>], n: usize) -> bool {
    let mut seen = vec![false; n];
    for (k, c) in cliques.iter().enumerate() {
        if let Some(p) = parent[k] {
            let inside =
                c.iter().filter(|&&v| seen[v]).all(|v| cliques[p].binary_search(v).is_ok());
            if !inside {
                return false;
            }
        } else if k > 0 {
            // A forest: a second root must not meet the earlier cliques.
            if c.iter().any(|&v| seen[v]) {
                return false;
            }
        }
        for &v in c {
            seen[v] = true;
        }
    }
    true
}

/// Merges overlapping cliques while Σ|K|³ + overhead·#blocks decreases (COSMO's clique-graph
/// rule, with the overhead), keeping a merge only if the merged cover still has a clique
/// tree with the running intersection property; returns the cliques in tree order and their
/// parents.
fn merge(
    cliques: Vec<Vec<usize>>,
    n: usize,
    overhead: f64,
) -> (Vec<Vec<usize>>, Vec<Option<usize>>) {
    let (mut cliques, mut parent) = clique_tree(cliques);
    let cube = |k: &[usize]| (k.len() as f64).powi(3);
    let mut refused: Vec<(Vec<usize>, Vec<usize>)> = Vec::new();
    loop {
        let mut best: Option<(f64, usize, usize)> = None;
        for a in 0..cliques.len() {
            for b in a + 1..cliques.len() {
                if intersection(&cliques[a], &cliques[b]) == 0
                    || refused.iter().any(|(x, y)| *x == cliques[a] && *y == cliques[b])
                {
                    continue;
                }
                let u = union(&cliques[a], &cliques[b]);
                let gain = cube(&cliques[a]) + cube(&cliques[b]) + overhead - cube(&u);
                if gain > 0.0 && best.is_none_or(|(g, _, _)| gain > g) {
                    best = Some((gain, a, b));
                }
            }
        }
        let Some((_, a, b)) = best else {
            return (cliques, parent);
        };
        let mut rest: Vec<Vec<usize>> = cliques
            .iter()
            .enumerate()
            .filter(|&(k, _)| k != a && k != b)
            .map(|(_, k)| k.clone())
            .collect();
        rest.push(union(&cliques[a], &cliques[b]));
        let (c2, p2) = clique_tree(maximal(rest));
        if running_intersection(&c2, &p2, n) {
            (cliques, parent) = (c2, p2);
        } else {
            refused.push((cliques[a].clone(), cliques[b].clone()));
        }
    }
}

/// The aggregate sparsity pattern of block b: the entries of C_b and of every A_{i,b} (the
/// vertices of a low-rank term's a × b pairs).
fn pattern(p: &SdpProblem, b: usize) -> Vec<Vec<bool>> {
    let n = p.blocks[b];
    let mut adj = vec![vec![false; n]; n];
    let mut mark = |m: &SymMatrix| {
        for &(i, j, v) in &m.entries {
            if v != 0.0 {
                adj[i][j] = true;
                adj[j][i] = true;
            }
        }
        for t in &m.low_rank {
            let (sa, sb) = (support(&t.a), support(&t.b));
            for &i in &sa {
                for &j in &sb {
                    adj[i][j] = true;
                    adj[j][i] = true;
                }
            }
        }
    };
    mark(&p.c_blocks[b]);
    for con in &p.constraints {
        mark(&con.a_blocks[b]);
    }
    adj
}

impl Chordal {
    /// [`Chordal::with_options`] with the default options.
    pub fn new(p: &SdpProblem) -> Result<Option<Self>, RelaxError> {
        Self::with_options(p, &ChordalOptions::default())
    }

    /// Decomposes every PSD block whose pattern has a chordal extension with more than one
    /// clique worth splitting; `None` when no block splits (solve the problem as it is).
    /// Errors are those of [`SdpProblem::validate`] and a non-finite or negative overhead.
    pub fn with_options(p: &SdpProblem, opts: &ChordalOptions) -> Result<Option<Self>, RelaxError> {
        p.validate()?;
        if !(opts.block_overhead.is_finite() && opts.block_overhead >= 0.0) {
            return Err(RelaxError::Parameter {
                field: "block_overhead".into(),
                value: opts.block_overhead,
                why: "must be finite and nonnegative",
            });
        }
        let mut splits = Vec::with_capacity(p.blocks.len());
        let mut blocks = Vec::new();
        let mut any = false;
        for (b, &n) in p.blocks.iter().enumerate() {
            let cliques = if n >= 3 { elimination_cliques(pattern(p, b)) } else { vec![] };
            let (cliques, parent) = merge(cliques, n, opts.block_overhead);
            if cliques.len() <= 1 || !running_intersection(&cliques, &parent, n) {
                splits.push(Err(blocks.len()));
                blocks.push(n);
                continue;
            }
            any = true;
            let mut pos = vec![vec![None; n]; cliques.len()];
            let mut owner = HashMap::new();
            for (k, c) in cliques.iter().enumerate() {
                for (a, &v) in c.iter().enumerate() {
                    pos[k][v] = Some(a);
                }
                for (a, &i) in c.iter().enumerate() {
                    for &j in &c[a..] {
                        owner.entry((i, j)).or_insert(k);
                    }
                }
            }
            let first = blocks.len();
            blocks.extend(cliques.iter().map(Vec::len));
            splits.push(Ok(BlockSplit { n, cliques, first, pos, owner }));
        }
        if !any {
            return Ok(None);
        }
        let mut out = Chordal {
            splits,
            n_constraints: p.constraints.len(),
            decomposed: SdpProblem::new(blocks, p.n_nonneg, p.n_free),
        };
        out.decomposed.c_lin = p.c_lin.clone();
        out.decomposed.offset = p.offset;
        out.decomposed.c_blocks = out.map_blocks(&p.c_blocks, "c_blocks")?;
        let mut constraints = Vec::with_capacity(p.constraints.len());
        for (i, con) in p.constraints.iter().enumerate() {
            constraints.push(SdpConstraint {
                a_blocks: out.map_blocks(&con.a_blocks, &format!("constraints[{i}]"))?,
                a_lin: con.a_lin.clone(),
                lower: con.lower,
                upper: con.upper,
            });
        }
        // Overlaps: every copy of an entry equals the owner's.
        let sizes = out.decomposed.blocks.clone();
        for split in out.splits.iter().flatten() {
            let mut keys: Vec<(&(usize, usize), &usize)> = split.owner.iter().collect();
            keys.sort_unstable();
            for (&(i, j), &o) in keys {
                for k in 0..split.cliques.len() {
                    if k == o {
                        continue;
                    }
                    let (Some(a), Some(bb)) = (split.pos[k][i], split.pos[k][j]) else {
                        continue;
                    };
                    let (Some(oa), Some(ob)) = (split.pos[o][i], split.pos[o][j]) else {
                        continue;
                    };
                    let mut con = SdpConstraint::new(&sizes, 0.0, 0.0);
                    con.a_blocks[split.first + k].add_entry(a, bb, 1.0);
                    con.a_blocks[split.first + o].add_entry(oa, ob, -1.0);
                    constraints.push(con);
                }
            }
        }
        out.decomposed.constraints = constraints;
        Ok(Some(out))
    }

    /// The decomposed SDP.
    pub fn problem(&self) -> &SdpProblem {
        &self.decomposed
    }

    /// Objective blocks of the original shape mapped onto the decomposed blocks (for a family
    /// that only changes the objective, e.g. with [`crate::IpmWorkspace::set_objective`]).
    /// An entry outside every clique is an error: the decomposition was built for another
    /// pattern.
    pub fn objective(&self, c_blocks: &[SymMatrix]) -> Result<Vec<SymMatrix>, RelaxError> {
        if c_blocks.len() != self.splits.len() {
            return Err(RelaxError::Shape {
                field: "c_blocks".into(),
                expected: format!("{} matrices (one per block)", self.splits.len()),
                found: format!("{}", c_blocks.len()),
            });
        }
        self.map_blocks(c_blocks, "c_blocks")
    }

    /// One matrix per original block → one per decomposed block: entries go to the owner of
    /// their pair, a low-rank term to the first clique holding its support (or, if none does,
    /// entry by entry).
    fn map_blocks(&self, mats: &[SymMatrix], field: &str) -> Result<Vec<SymMatrix>, RelaxError> {
        let mut out: Vec<SymMatrix> =
            self.decomposed.blocks.iter().map(|&d| SymMatrix::zeros(d)).collect();
        for (b, m) in mats.iter().enumerate() {
            let split = match &self.splits[b] {
                Err(idx) => {
                    out[*idx] = m.clone();
                    continue;
                }
                Ok(s) => s,
            };
            let name = || format!("{field}[{b}]");
            for &(i, j, v) in &m.entries {
                if v != 0.0 {
                    put(split, &mut out, i, j, v, name)?;
                }
            }
            for t in &m.low_rank {
                let verts = union(&support(&t.a), &support(&t.b));
                if let Some(k) = split.clique_of(&verts) {
                    let c = &split.cliques[k];
                    out[split.first + k].low_rank.push(SymOuter {
                        weight: t.weight,
                        a: c.iter().map(|&v| t.a[v]).collect(),
                        b: c.iter().map(|&v| t.b[v]).collect(),
                    });
                    continue;
                }
                // ½w(a bᵀ + b aᵀ) entry by entry, upper triangle.
                for &i in &verts {
                    for &j in &verts {
                        if i > j {
                            continue;
                        }
                        let v = if i == j {
                            t.weight * t.a[i] * t.b[i]
                        } else {
                            0.5 * t.weight * (t.a[i] * t.b[j] + t.b[i] * t.a[j])
                        };
                        if v != 0.0 {
                            put(split, &mut out, i, j, v, name)?;
                        }
                    }
                }
            }
        }
        Ok(out)
    }

    /// A solution of the original SDP from one of [`Chordal::problem`]: each split block is
    /// the max-determinant completion of its clique blocks along the clique tree, y keeps the
    /// original constraints' multipliers (the overlap equalities' only move weight between
    /// cliques), and S_b is the sum of the clique blocks' slacks, i.e. C_b − Σᵢ yᵢ A_{i,b} up
    /// to the solve's dual residual, as for a whole solve. Objectives, status,
    /// iterations and the residuals (of the decomposed problem) are carried over; call
    /// [`SdpSolution::evaluate`] for the original problem's residuals. A solution that does
    /// not fit [`Chordal::problem`] or an `original` of other block sides is returned
    /// unchanged; a solution without every slack block gets no S.
    pub fn recover(&self, original: &SdpProblem, sol: SdpSolution) -> SdpSolution {
        let sides_match = original.blocks.len() == self.splits.len()
            && self.splits.iter().zip(&original.blocks).all(|(split, &n)| match split {
                Err(idx) => self.decomposed.blocks.get(*idx) == Some(&n),
                Ok(s) => s.n == n,
            });
        if !sides_match || sol.check_shapes(&self.decomposed).is_err() {
            return sol;
        }
        let mut x_blocks = Vec::with_capacity(self.splits.len());
        for split in &self.splits {
            match split {
                Err(idx) => x_blocks.push(sol.x_blocks[*idx].clone()),
                Ok(s) => x_blocks.push(complete(s, &sol.x_blocks[s.first..])),
            }
        }
        let y: Vec<f64> = sol.y.iter().take(self.n_constraints).copied().collect();
        // S_b = Σ_K P_Kᵀ S_K P_K: every entry of C_b and A_{i,b} went to one clique, and the
        // overlap equalities' terms cancel in the sum, so this is C_b − Σᵢ yᵢA_{i,b} less the
        // same dual residual as the decomposed slacks.
        // Without every clique's slack there is no S to sum.
        let with_s = sol.s_blocks.len() == self.decomposed.blocks.len();
        let s_blocks = if !with_s {
            Vec::new()
        } else {
            self.splits
                .iter()
                .zip(&original.blocks)
                .map(|(split, &n)| match split {
                    Err(idx) => sol.s_blocks[*idx].clone(),
                    Ok(sp) => {
                        let mut s = Mat::<f64>::zeros(n, n);
                        for (k, c) in sp.cliques.iter().enumerate() {
                            let sk = &sol.s_blocks[sp.first + k];
                            for (b, &j) in c.iter().enumerate() {
                                for (a, &i) in c.iter().enumerate() {
                                    s[(i, j)] += sk[(a, b)];
                                }
                            }
                        }
                        s
                    }
                })
                .collect()
        };
        SdpSolution { x_blocks, y, s_blocks, ..sol }
    }
}

/// Adds v at (i, j) of the original block to the owner clique's block.
fn put(
    split: &BlockSplit,
    out: &mut [SymMatrix],
    i: usize,
    j: usize,
    v: f64,
    field: impl Fn() -> String,
) -> Result<(), RelaxError> {
    let (i, j) = (i.min(j), i.max(j));
    let missing = || RelaxError::Shape {
        field: field(),
        expected: "entries inside the chordal pattern it was decomposed for".into(),
        found: format!("entry ({i}, {j})"),
    };
    let k = *split.owner.get(&(i, j)).ok_or_else(missing)?;
    let (Some(a), Some(c)) = (split.pos[k][i], split.pos[k][j]) else { return Err(missing()) };
    out[split.first + k].add_entry(a, c, v);
    Ok(())
}

/// The max-determinant completion of the clique blocks `xs` (in tree order): clique k adds
/// its rows R = K \ S (S = K ∩ parent) and the unspecified entries
/// X(R, V∖S) = X(R, S) X(S, S)⁺ X(S, V∖S) towards the vertices V seen so far.
fn complete(s: &BlockSplit, xs: &[Mat<f64>]) -> Mat<f64> {
    let n = s.n;
    let mut x = Mat::<f64>::zeros(n, n);
    let mut seen: Vec<usize> = Vec::with_capacity(n);
    let mut is_seen = vec![false; n];
    for (k, c) in s.cliques.iter().enumerate() {
        let xk = &xs[k];
        let sep: Vec<usize> = c.iter().copied().filter(|&v| is_seen[v]).collect();
        let new: Vec<usize> = c.iter().copied().filter(|&v| !is_seen[v]).collect();
        // The clique's own entries: every pair with a new vertex (the separator's block is
        // already held, from an earlier clique's copy).
        for (a, &i) in c.iter().enumerate() {
            for (bb, &j) in c.iter().enumerate() {
                if !is_seen[i] || !is_seen[j] {
                    x[(i, j)] = 0.5 * (xk[(a, bb)] + xk[(bb, a)]);
                }
            }
        }
        let others: Vec<usize> =
            seen.iter().copied().filter(|v| sep.binary_search(v).is_err()).collect();
        if !sep.is_empty() && !others.is_empty() && !new.is_empty() {
            // X(R, others) = X(R, S) X(S, S)⁺ X(S, others).
            let ns = sep.len();
            let xss = Mat::from_fn(ns, ns, |a, b| x[(sep[a], sep[b])]);
            let pinv = pseudo_inverse(&xss);
            let xrs = Mat::from_fn(new.len(), ns, |a, b| x[(new[a], sep[b])]);
            let xso = Mat::from_fn(ns, others.len(), |a, b| x[(sep[a], others[b])]);
            let fill = &xrs * &pinv * &xso;
            for (a, &i) in new.iter().enumerate() {
                for (b, &j) in others.iter().enumerate() {
                    x[(i, j)] = fill[(a, b)];
                    x[(j, i)] = fill[(a, b)];
                }
            }
        }
        for &v in &new {
            is_seen[v] = true;
        }
        seen.extend(new);
        seen.sort_unstable();
    }
    x
}

/// The pseudo-inverse of a small symmetric PSD matrix (eigenvalues below 1e-12·λ_max
/// dropped).
fn pseudo_inverse(a: &Mat<f64>) -> Mat<f64> {
    let n = a.nrows();
    let Ok(e) = a.self_adjoint_eigen(Side::Lower) else {
        return Mat::zeros(n, n);
    };
    let (u, s) = (e.U(), e.S());
    let lmax = (0..n).map(|i| s[i].abs()).fold(0.0, f64::max);
    Mat::from_fn(n, n, |i, j| {
        (0..n).filter(|&k| s[k] > 1e-12 * lmax).map(|k| u[(i, k)] * u[(j, k)] / s[k]).sum::<f64>()
    })
}

/// Any backend with the chordal decomposition in front: [`Chordal::new`], solve the
/// decomposed SDP, [`Chordal::recover`] and [`SdpSolution::evaluate`] on the original.
#[derive(Debug, Clone, Default)]
pub struct ChordalSolver<S> {
    /// The backend that solves the decomposed SDP.
    pub inner: S,
    /// How to decompose.
    pub options: ChordalOptions,
}

impl<S: SdpSolver> SdpSolver for ChordalSolver<S> {
    fn solve(&mut self, problem: &SdpProblem) -> Result<SdpSolution, RelaxError> {
        let t0 = std::time::Instant::now();
        let Some(ch) = Chordal::with_options(problem, &self.options)? else {
            return self.inner.solve(problem);
        };
        let sol = self.inner.solve(ch.problem())?;
        let mut sol = ch.recover(problem, sol);
        sol.evaluate(problem)?;
        sol.solve_time_s = t0.elapsed().as_secs_f64();
        Ok(sol)
    }

    fn name(&self) -> &'static str {
        "chordal"
    }
}
