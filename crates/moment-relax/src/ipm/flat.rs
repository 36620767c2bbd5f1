//! Column-major kernels on the Schur complement M (side m, up to a few hundred rows for
//! RLT-tightened relaxations): its Cholesky factorization, solves with the factor, and the
//! product with M stored as its lower triangle.
//!
//! At m ≈ 200 these kernels are most of an interior-point iteration, so they are vectorized:
//! pulp picks AVX2 + FMA at run time where the CPU has them (a plain x86-64 build may only
//! assume SSE2) and scalar code elsewhere. Every entry point dispatches once, and every
//! helper is `#[inline(always)]` so that it is compiled inside the dispatched function with
//! the wider instruction set.

use pulp::{Arch, Simd, WithSimd};

use super::simd::{axpy, dot, scale, sub4};

/// In-place Cholesky factorization of the m×m matrix `a` (column-major, lower triangle read;
/// the upper triangle is not touched).
///
/// Pivots that have lost all but a 1e-14 fraction of their original size are *frozen*: the
/// diagonal becomes 1e32 and the column below it zero, so that solves return 0 in those
/// components. A Schur complement of linearly dependent rows is singular, and freezing keeps
/// the solve exact on its range. Returns the number of frozen pivots, or None if an entry is
/// not finite.
pub(crate) fn cholesky_flat(a: &mut [f64], m: usize) -> Option<usize> {
    debug_assert!(a.len() >= m * m);
    Arch::new().dispatch(Cholesky { a, m })
}

/// In-place Cholesky factorization of the symmetric positive definite m×m matrix `a`
/// (column-major, lower triangle read, upper untouched) without pivot freezing: false as soon
/// as a pivot is not positive and finite, i.e. when `a` is not (numerically) positive
/// definite. The interior-point method's factorizations of X and Z and its
/// positive-definiteness tests use it: at the moment matrices' sides (≤ 40) it took half the
/// time of faer's `cholesky_in_place` (17: 0.74 vs 1.57 µs; 25: 1.45 vs 2.47 µs; 35: 2.8 vs
/// 5.5 µs on this project's machine), whose blocked setup outweighs the arithmetic there.
pub(crate) fn cholesky_strict(a: &mut [f64], m: usize) -> bool {
    debug_assert!(a.len() >= m * m);
    Arch::new().dispatch(StrictCholesky { a, m })
}

/// Solves (L Lᵀ) x = b in place for the lower factor of [`cholesky_flat`].
pub(crate) fn chol_solve_flat(l: &[f64], m: usize, b: &mut [f64]) {
    debug_assert!(l.len() >= m * m && b.len() >= m);
    Arch::new().dispatch(CholSolve { l, m, b })
}

/// out = M v for a symmetric M stored in its lower triangle (column-major).
pub(crate) fn sym_lower_matvec(mlow: &[f64], m: usize, v: &[f64], out: &mut [f64]) {
    debug_assert!(mlow.len() >= m * m && v.len() >= m && out.len() >= m);
    Arch::new().dispatch(SymMatvec { mlow, m, v, out })
}

struct Cholesky<'a> {
    a: &'a mut [f64],
    m: usize,
}

struct StrictCholesky<'a> {
    a: &'a mut [f64],
    m: usize,
}

impl WithSimd for StrictCholesky<'_> {
    type Output = bool;

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> bool {
        cholesky_columns::<S, true>(simd, self.a, self.m).is_some()
    }
}

impl WithSimd for Cholesky<'_> {
    type Output = Option<usize>;

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> Option<usize> {
        cholesky_columns::<S, false>(simd, self.a, self.m)
    }
}

/// Left-looking factorization: column j receives the updates of the earlier columns four at a
/// time, so that it is loaded and stored once per four. (A panel-blocked variant that reads
/// each earlier column once per four columns measured only 5 % faster at m = 211 on this
/// project's 2-core EPYC, slower below m ≈ 80, and its different summation order moved the
/// pivot freezing of degenerate order-2 Schur complements; it was not kept.)
/// With `STRICT` a pivot that is not positive fails (None) instead of being frozen.
#[inline(always)]
fn cholesky_columns<S: Simd, const STRICT: bool>(
    simd: S,
    a: &mut [f64],
    m: usize,
) -> Option<usize> {
    let mut frozen = 0;
    for j in 0..m {
        let (left, right) = a.split_at_mut(j * m);
        let colj = &mut right[j..m];
        let orig = colj[0];
        if !orig.is_finite() {
            return None;
        }
        let mut k = 0;
        while k + 4 <= j {
            let c = [
                &left[k * m + j..(k + 1) * m],
                &left[(k + 1) * m + j..(k + 2) * m],
                &left[(k + 2) * m + j..(k + 3) * m],
                &left[(k + 3) * m + j..(k + 4) * m],
            ];
            sub4(simd, colj, [c[0][0], c[1][0], c[2][0], c[3][0]], c);
            k += 4;
        }
        for k in k..j {
            let ck = &left[k * m + j..(k + 1) * m];
            if ck[0] != 0.0 {
                axpy(simd, colj, -ck[0], ck);
            }
        }
        if STRICT {
            let d = colj[0];
            if !(d > 0.0 && d.is_finite()) {
                return None;
            }
            let l = d.sqrt();
            colj[0] = l;
            scale(simd, &mut colj[1..], 1.0 / l);
        } else if !pivot(simd, colj, orig, &mut frozen) {
            return None;
        }
    }
    Some(frozen)
}

/// Finishes column j (`col` = rows j..m, updated): takes the square root of the pivot and
/// scales the column, or freezes a pivot that has lost all but 1e-14 of its original size.
/// False if the pivot is not finite.
#[inline(always)]
fn pivot<S: Simd>(simd: S, col: &mut [f64], orig: f64, frozen: &mut usize) -> bool {
    let d = col[0];
    if !d.is_finite() {
        return false;
    }
    if d <= 1e-14 * orig.abs() || d <= f64::MIN_POSITIVE {
        *frozen += 1;
        col[0] = 1e32;
        col[1..].fill(0.0);
    } else {
        let l = d.sqrt();
        col[0] = l;
        scale(simd, &mut col[1..], 1.0 / l);
    }
    true
}

struct CholSolve<'a> {
    l: &'a [f64],
    m: usize,
    b: &'a mut [f64],
}

impl WithSimd for CholSolve<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) {
        let Self { l, m, b } = self;
        // L y = b by columns (axpy), then Lᵀ x = y by rows of Lᵀ = columns of L (dot).
        for j in 0..m {
            let col = &l[j * m + j..(j + 1) * m];
            let v = b[j] / col[0];
            b[j] = v;
            if v != 0.0 {
                axpy(simd, &mut b[j + 1..m], -v, &col[1..]);
            }
        }
        for j in (0..m).rev() {
            let col = &l[j * m + j..(j + 1) * m];
            let v = b[j] - dot(simd, &col[1..], &b[j + 1..m]);
            b[j] = v / col[0];
        }
    }
}

struct SymMatvec<'a> {
    mlow: &'a [f64],
    m: usize,
    v: &'a [f64],
    out: &'a mut [f64],
}

impl WithSimd for SymMatvec<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) {
        let Self { mlow, m, v, out } = self;
        out[..m].fill(0.0);
        for j in 0..m {
            let col = &mlow[j * m + j..(j + 1) * m];
            let vj = v[j];
            // Column j below the diagonal serves both out[j+1..] (as a column) and out[j]
            // (as row j of the upper triangle).
            let below = &col[1..];
            axpy(simd, &mut out[j + 1..m], vj, below);
            out[j] += col[0] * vj + dot(simd, below, &v[j + 1..m]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    }

    /// The strict factorization reproduces A = L Lᵀ on positive definite matrices of every
    /// SIMD tail length and refuses A − (λ_min + ε)I, whose smallest eigenvalue is −ε.
    #[test]
    fn strict_cholesky_factors_definite_and_refuses_indefinite_matrices() {
        use faer::{Mat, Side};
        let mut seed = 11;
        for m in [1usize, 2, 3, 4, 5, 7, 8, 9, 17, 25, 35] {
            let g: Vec<f64> = (0..m * m).map(|_| lcg(&mut seed)).collect();
            let a = Mat::from_fn(m, m, |i, j| {
                (0..m).map(|k| g[i * m + k] * g[j * m + k]).sum::<f64>()
                    + if i == j { 0.1 } else { 0.0 }
            });
            let mut flat: Vec<f64> = (0..m * m).map(|t| a[(t % m, t / m)]).collect();
            assert!(cholesky_strict(&mut flat, m), "m = {m}");
            for j in 0..m {
                for i in j..m {
                    let llt: f64 = (0..=j).map(|k| flat[k * m + i] * flat[k * m + j]).sum();
                    assert!((llt - a[(i, j)]).abs() < 1e-12 * (1.0 + a[(i, j)].abs()), "m = {m}");
                }
            }
            let lmin = a.self_adjoint_eigenvalues(Side::Lower).unwrap()[0];
            let shifted =
                Mat::from_fn(m, m, |i, j| a[(i, j)] - if i == j { lmin + 1e-6 } else { 0.0 });
            let mut flat: Vec<f64> = (0..m * m).map(|t| shifted[(t % m, t / m)]).collect();
            assert!(!cholesky_strict(&mut flat, m), "m = {m}: accepted an indefinite matrix");
        }
        let mut nan = vec![1.0, f64::NAN, f64::NAN, 1.0];
        assert!(!cholesky_strict(&mut nan, 2));
    }

    /// The four-column update must give the factor of a full-rank matrix (L Lᵀ = A) and
    /// freeze exactly the dependent rows of a rank-deficient one. Sizes cover every SIMD
    /// tail length and the RLT-sized m = 211.
    #[test]
    fn schur_cholesky_factors_and_freezes_dependent_rows() {
        let mut seed = 3u64;
        for m in [1usize, 3, 5, 7, 30, 211] {
            for rank in [m, m / 2 + 1] {
                let g: Vec<f64> = (0..m * rank).map(|_| lcg(&mut seed)).collect();
                let w: Vec<f64> = (0..m).map(|i| 1.0 + i as f64).collect();
                let mut a = vec![0.0; m * m];
                for j in 0..m {
                    for i in 0..m {
                        let v: f64 = (0..rank).map(|k| g[k * m + i] * g[k * m + j]).sum();
                        a[j * m + i] = v * (w[i] * w[j]).sqrt();
                    }
                }
                let orig = a.clone();
                let frozen = cholesky_flat(&mut a, m).expect("finite");
                if rank == m {
                    assert_eq!(frozen, 0, "m {m}");
                    let mut err: f64 = 0.0;
                    for j in 0..m {
                        for i in j..m {
                            let v: f64 = (0..=j).map(|k| a[k * m + i] * a[k * m + j]).sum();
                            err = err.max((v - orig[j * m + i]).abs());
                        }
                    }
                    assert!(err <= 1e-10 * m as f64 * m as f64, "m {m}: {err:e}");
                } else {
                    // Never an independent pivot; nearly every dependent one (an exact zero
                    // pivot can keep a rounding residue just above the 1e-14 threshold at
                    // m = 211, which the range solve below must survive).
                    let dependent = m - rank;
                    assert!(frozen <= dependent, "m {m}: {frozen} of {dependent}");
                    assert!(
                        frozen + 1 + dependent / 50 >= dependent,
                        "m {m}: {frozen} of {dependent}"
                    );
                }
                // A right-hand side in the range of A is solved to working accuracy in
                // both cases.
                let c: Vec<f64> = (0..m).map(|_| lcg(&mut seed)).collect();
                let b: Vec<f64> =
                    (0..m).map(|i| (0..m).map(|j| orig[j * m + i] * c[j]).sum()).collect();
                let mut x = b.clone();
                chol_solve_flat(&a, m, &mut x);
                let bn = b.iter().map(|v| v * v).sum::<f64>().sqrt();
                let rn = (0..m)
                    .map(|i| {
                        let ax: f64 = (0..m).map(|j| orig[j * m + i] * x[j]).sum();
                        (ax - b[i]).powi(2)
                    })
                    .sum::<f64>()
                    .sqrt();
                assert!(rn <= 1e-6 * bn, "m {m}: residual {rn:e} of {bn:e}");
            }
        }
    }

    #[test]
    fn non_finite_entries_are_reported() {
        let mut a = vec![4.0, 1.0, 1.0, f64::NAN];
        assert_eq!(cholesky_flat(&mut a, 2), None);
        let mut a = vec![f64::INFINITY, 0.0, 0.0, 1.0];
        assert_eq!(cholesky_flat(&mut a, 2), None);
    }

    /// The product with the lower triangle equals the full symmetric product, for every
    /// tail length of the vector loops.
    #[test]
    fn lower_matvec_matches_the_full_product() {
        let mut seed = 11u64;
        for m in [1usize, 2, 3, 4, 5, 8, 9, 17, 64] {
            let mut full = vec![0.0; m * m];
            for j in 0..m {
                for i in j..m {
                    let v = lcg(&mut seed);
                    full[j * m + i] = v;
                    full[i * m + j] = v;
                }
            }
            // Garbage above the diagonal must be ignored.
            let mut low = full.clone();
            for j in 0..m {
                for i in 0..j {
                    low[j * m + i] = f64::NAN;
                }
            }
            let v: Vec<f64> = (0..m).map(|_| lcg(&mut seed)).collect();
            let mut out = vec![0.0; m];
            sym_lower_matvec(&low, m, &v, &mut out);
            for i in 0..m {
                let want: f64 = (0..m).map(|j| full[j * m + i] * v[j]).sum();
                assert!((out[i] - want).abs() <= 1e-14 * m as f64, "m {m} row {i}");
            }
        }
    }
}
