//! The moment block of a solved relaxation: ranks, the flat-extension test and atom
//! extraction (Curto–Fialkow flatness, Henrion–Lasserre extraction).

use faer::{Mat, Side};

use crate::monomial::Monomial;

/// The moment matrix M_k(y) of a solution, indexed by its monomial basis.
#[derive(Debug, Clone)]
pub struct MomentMatrix {
    /// The basis (graded lexicographic, constant first).
    pub basis: Vec<Monomial>,
    /// `M[a][b]` ≈ y_{m_a·m_b}.
    pub matrix: Mat<f64>,
}

/// Result of the flat-extension test on the moment matrix of an order-k relaxation.
#[derive(Debug, Clone, PartialEq)]
pub struct FlatExtension {
    /// rank M_s for s = 0..=k (by relative eigenvalue tolerance).
    pub ranks: Vec<usize>,
    /// The degree shift d_v = max(1, ⌈deg g/2⌉ over the constraints).
    pub dv: usize,
    /// The smallest s with rank M_s = rank M_{s−d_v} (s ≥ d_v), if any: then the moments
    /// come from a measure with rank M_s atoms, all of them global minimizers when the
    /// relaxation is exact.
    pub flat_at: Option<usize>,
    /// The extracted atoms when flat (possibly empty if extraction failed numerically).
    pub atoms: Vec<Vec<f64>>,
}

impl MomentMatrix {
    /// Number of variables (the degree-1 part of the basis).
    pub fn n_vars(&self) -> usize {
        self.basis.iter().filter(|m| m.degree() == 1).count()
    }

    /// The leading principal block over the basis monomials of degree ≤ d.
    pub fn truncated(&self, d: usize) -> Mat<f64> {
        let s = self.basis.iter().take_while(|m| m.degree() <= d).count();
        Mat::from_fn(s, s, |i, j| self.matrix[(i, j)])
    }

    /// The order-1 block [1 xᵀ; x X].
    pub fn order1(&self) -> Mat<f64> {
        self.truncated(1)
    }

    /// The first moments y_{xᵢ} = M[0][1 + i].
    pub fn first_moments(&self) -> Vec<f64> {
        (0..self.n_vars())
            .map(|i| self.matrix[(0, 1 + i)] / self.matrix[(0, 0)].max(f64::MIN_POSITIVE))
            .collect()
    }

    /// y_m read from the first entry (row by row) of the matrix that holds m.
    pub fn moment(&self, m: &Monomial) -> Option<f64> {
        for a in 0..self.basis.len() {
            for b in a..self.basis.len() {
                if &self.basis[a].mul(&self.basis[b]) == m {
                    return Some(self.matrix[(a, b)]);
                }
            }
        }
        None
    }

    /// Eigenvalues of a principal block, descending.
    pub(crate) fn eigenvalues_desc(m: &Mat<f64>) -> Vec<f64> {
        let mut ev = m.self_adjoint_eigenvalues(Side::Lower).unwrap_or_default();
        ev.reverse();
        ev
    }

    /// Rank with eigenvalues above `tol·λ_max` counted.
    pub fn rank_of(m: &Mat<f64>, tol: f64) -> usize {
        let ev = Self::eigenvalues_desc(m);
        let top = ev.first().copied().unwrap_or(0.0);
        if top <= 0.0 {
            return 0;
        }
        ev.iter().filter(|&&l| l > tol * top).count()
    }

    /// The flat-extension test with relative rank tolerance `tol` and degree shift `dv`,
    /// extracting atoms when it holds.
    pub fn flat_extension(&self, dv: usize, tol: f64) -> FlatExtension {
        let k = self.basis.last().map_or(0, |m| m.degree());
        let ranks: Vec<usize> = (0..=k).map(|s| Self::rank_of(&self.truncated(s), tol)).collect();
        let dv = dv.max(1);
        let flat_at = (dv..=k).find(|&s| ranks[s] == ranks[s - dv]);
        let atoms = match flat_at {
            Some(s) => self.extract_atoms(s, ranks[s], tol).unwrap_or_default(),
            None => Vec::new(),
        };
        FlatExtension { ranks, dv, flat_at, atoms }
    }

    /// Henrion–Lasserre extraction from the flat block M_s of rank r: factor M_s = VVᵀ,
    /// reduce V to column echelon form (pivots are independent monomials w, all of degree
    /// < s by flatness), read the multiplication matrices N_i from the rows of xᵢ·w, and
    /// take common eigenvectors of a random combination of the N_i.
    fn extract_atoms(&self, s: usize, r: usize, tol: f64) -> Option<Vec<Vec<f64>>> {
        let n = self.n_vars();
        let ms = self.truncated(s);
        let size = ms.nrows();
        if r == 0 {
            return None;
        }
        let eig = ms.self_adjoint_eigen(Side::Lower).ok()?;
        let (u, sv) = (eig.U(), eig.S().column_vector());
        // V = U_r Λ_r^{1/2} (top r eigenpairs; faer sorts ascending).
        let mut v = Mat::<f64>::from_fn(size, r, |i, j| {
            let c = size - 1 - j;
            u[(i, c)] * sv[c].max(0.0).sqrt()
        });
        // Column echelon form by Gauss–Jordan with complete pivoting over the rows of degree
        // < s (flatness puts the full rank there, and x_i·w must stay inside the basis).
        let mut pivots: Vec<usize> = Vec::new();
        let low: Vec<usize> = (0..size).filter(|&i| self.basis[i].degree() < s).collect();
        let mut used = vec![false; size];
        let scale = (0..size)
            .flat_map(|i| (0..r).map(move |j| (i, j)))
            .fold(0.0_f64, |a, (i, j)| a.max(v[(i, j)].abs()));
        for col in 0..r {
            let mut best = (usize::MAX, col, 0.0_f64);
            for &row in &low {
                if used[row] {
                    continue;
                }
                for j in col..r {
                    if v[(row, j)].abs() > best.2 {
                        best = (row, j, v[(row, j)].abs());
                    }
                }
            }
            let (row, jbest, piv) = best;
            if row == usize::MAX || piv <= tol * scale {
                break;
            }
            for i in 0..size {
                let t = v[(i, col)];
                v[(i, col)] = v[(i, jbest)];
                v[(i, jbest)] = t;
            }
            let p = v[(row, col)];
            for i in 0..size {
                v[(i, col)] /= p;
            }
            for j in 0..r {
                if j != col {
                    let f = v[(row, j)];
                    if f != 0.0 {
                        for i in 0..size {
                            v[(i, j)] -= f * v[(i, col)];
                        }
                    }
                }
            }
            used[row] = true;
            pivots.push(row);
        }
        if pivots.len() != r {
            return None;
        }
        let index_of = |m: &Monomial| self.basis[..size].iter().position(|b| b == m);
        let mut mult: Vec<Mat<f64>> = Vec::with_capacity(n);
        for i in 0..n {
            let mut ni = Mat::<f64>::zeros(r, r);
            for (jr, &pr) in pivots.iter().enumerate() {
                let xw = self.basis[pr].mul(&Monomial::var(i as u16));
                let idx = index_of(&xw)?;
                for c in 0..r {
                    ni[(jr, c)] = v[(idx, c)];
                }
            }
            mult.push(ni);
        }
        // A fixed "random" convex combination keeps the extraction deterministic.
        let weights: Vec<f64> =
            (0..n).map(|i| 1.0 + 0.618_033_988_75 * ((i as f64 * 0.754_877_666) % 1.0)).collect();
        let wsum: f64 = weights.iter().sum();
        let nmat = Mat::<f64>::from_fn(r, r, |a, b| {
            (0..n).map(|i| weights[i] * mult[i][(a, b)]).sum::<f64>() / wsum
        });
        let evals = nmat.eigenvalues().ok()?;
        let mut atoms = Vec::with_capacity(r);
        for ev in evals {
            let mu = ev.re;
            // Inverse iteration for a real eigenvector of N at μ.
            let shift = mu + 1e-10 * (1.0 + mu.abs());
            let a =
                Mat::<f64>::from_fn(r, r, |i, j| nmat[(i, j)] - if i == j { shift } else { 0.0 });
            let lu = a.partial_piv_lu();
            let mut x = Mat::<f64>::from_fn(r, 1, |i, _| 1.0 + 0.1 * i as f64);
            for _ in 0..3 {
                use faer::linalg::solvers::Solve;
                x = lu.solve(&x);
                let nrm = (0..r).map(|i| x[(i, 0)] * x[(i, 0)]).sum::<f64>().sqrt();
                if !nrm.is_finite() || nrm == 0.0 {
                    return None;
                }
                for i in 0..r {
                    x[(i, 0)] /= nrm;
                }
            }
            let atom: Vec<f64> = mult
                .iter()
                .map(|ni| {
                    let mut num = 0.0;
                    for a in 0..r {
                        let mut t = 0.0;
                        for b in 0..r {
                            t += ni[(a, b)] * x[(b, 0)];
                        }
                        num += x[(a, 0)] * t;
                    }
                    num
                })
                .collect();
            atoms.push(atom);
        }
        Some(atoms)
    }
}
