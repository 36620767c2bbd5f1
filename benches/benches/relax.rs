//! Order-1 moment relaxations of the pivoting projection built through `moment-relax` from the
//! public instances: Proposition 1 (LCP-based, X of side 25) and Proposition 2 (MIQP-based with
//! s ∈ {0, 1}¹⁰ as s(s − 1) = 0, side 35). Per-solve time of the native interior-point method,
//! and of clarabel on the same SDPs when built with the `clarabel` feature. Iteration counts
//! and the objectives are printed before each group.
//!
//! The native method's defaults take the binaries s out of Proposition 2's block (the leaf
//! elimination, 35 → 25) and reduce both blocks to the 17 directions of [1, δ] the rows see
//! (the range reduction). Each group also times, in the same run, session 7's defaults
//! (`native-previous`: no centering rescue, refinement from the first iteration) and the
//! problem as given (`native-whole`: neither reduction), and the Proposition 2 group the
//! native method behind the chordal decomposition (`ChordalSolver`), which splits its side-35
//! block into [1, δ] and small [1, s] blocks.
//!
//! `cargo bench -p c3-benches --bench relax` (native only)
//! `cargo bench -p c3-benches --bench relax --features clarabel` (native and clarabel)
#![allow(clippy::print_stderr, missing_docs)]

use c3_admm::ProjectionProblemData;
use c3_benches::{PIVOT_PROJECTIONS, load_projections};
use criterion::{Criterion, criterion_group, criterion_main};
use moment_relax::{
    AffineForm, ChordalSolver, IpmSettings, NativeIpm, Polynomial, Pop, Relaxation, SdpProblem,
    SdpSolver,
};
use std::hint::black_box;

/// One public projection in its row form (E, F, H and U as rows), as the relaxations read it.
struct Projection(ProjectionProblemData);

impl std::ops::Deref for Projection {
    type Target = ProjectionProblemData;
    fn deref(&self) -> &ProjectionProblemData {
        &self.0
    }
}

impl Projection {
    fn g_row(&self, i: usize) -> Vec<f64> {
        let mut r = self.e[i].clone();
        r.extend_from_slice(&self.f[i]);
        r.extend_from_slice(&self.h[i]);
        r
    }

    /// (δ − z)ᵀU(δ − z) over variables starting at `off`.
    fn objective(&self, off: usize) -> Polynomial {
        let n = self.n_x + self.n_lambda + self.n_u;
        let d: Vec<Polynomial> =
            (0..n).map(|i| Polynomial::var((off + i) as u16) - self.z[i]).collect();
        let mut f = Polynomial::zero();
        for i in 0..n {
            for j in 0..n {
                if self.u[i][j] != 0.0 {
                    f = f + self.u[i][j] * &d[i] * &d[j];
                }
            }
        }
        f
    }

    /// Proposition 1: gᵢ(δ) ≥ 0, λᵢ ≥ 0, λᵀg(δ) = 0, over δ (n = 24).
    fn prop1(&self) -> SdpProblem {
        let n = self.n_x + self.n_lambda + self.n_u;
        let mut r = Relaxation::new(&Pop::new(n, self.objective(0)), 1).expect("valid POP");
        let mut pairs = Vec::new();
        for i in 0..self.n_lambda {
            let g = AffineForm::new(self.c[i], self.g_row(i));
            let lam = AffineForm::var(n, self.n_x + i);
            r.add_affine_row(&g, 0.0, f64::INFINITY).expect("row");
            r.add_affine_row(&lam, 0.0, f64::INFINITY).expect("row");
            pairs.push((lam, g));
        }
        r.add_product_sum(&pairs, 0.0, 0.0).expect("complementarity");
        r.sdp().clone()
    }

    /// Proposition 2 over (s, δ) (n = 34): M s ≥ g(δ) ≥ 0, M(1 − s) ≥ λ ≥ 0, s(s − 1) = 0.
    fn prop2(&self) -> SdpProblem {
        let nl = self.n_lambda;
        let nd = self.n_x + nl + self.n_u;
        let n = nl + nd;
        let m = self.big_m;
        let mut pop = Pop::new(n, self.objective(nl));
        for i in 0..nl {
            let s = Polynomial::var(i as u16);
            pop = pop.equality(&s * &s - &s);
        }
        let mut r = Relaxation::new(&pop, 1).expect("valid POP");
        let lifted = |c0: f64, s: &[(usize, f64)], delta: &[f64]| {
            let mut v = vec![0.0; n];
            for &(k, a) in s {
                v[k] = a;
            }
            v[nl..].copy_from_slice(delta);
            AffineForm::new(c0, v)
        };
        for i in 0..nl {
            let g = self.g_row(i);
            let neg: Vec<f64> = g.iter().map(|v| -v).collect();
            let mut e_lam = vec![0.0; nd];
            e_lam[self.n_x + i] = 1.0;
            let neg_lam: Vec<f64> = e_lam.iter().map(|v| -v).collect();
            r.add_affine_row(&lifted(-self.c[i], &[(i, m)], &neg), 0.0, f64::INFINITY)
                .expect("row");
            r.add_affine_row(&lifted(self.c[i], &[], &g), 0.0, f64::INFINITY).expect("row");
            r.add_affine_row(&lifted(m, &[(i, -m)], &neg_lam), 0.0, f64::INFINITY).expect("row");
            r.add_affine_row(&lifted(0.0, &[], &e_lam), 0.0, f64::INFINITY).expect("row");
        }
        r.sdp().clone()
    }
}

fn instances() -> Vec<Projection> {
    let all = load_projections(PIVOT_PROJECTIONS).expect("public projections");
    all.into_iter().step_by(6).take(10).map(|p| Projection(p.into())).collect()
}

fn report(name: &str, solver: &mut dyn SdpSolver, sdps: &[SdpProblem]) {
    let mut iters = Vec::new();
    let mut objs = Vec::new();
    for p in sdps {
        let s = solver.solve(p).expect("well-formed SDP");
        iters.push(s.iterations);
        objs.push(format!("{:.6}", s.dual_objective));
    }
    eprintln!(
        "{name}: side {} with {} constraints, iterations {iters:?}, f* {objs:?}",
        sdps[0].blocks[0],
        sdps[0].constraints.len()
    );
}

/// Reports `solver` on `sdps`, then times it cycling through them.
fn bench_solver(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    label: &str,
    name: &str,
    solver: &mut dyn SdpSolver,
    sdps: &[SdpProblem],
) {
    report(&format!("{label} {name}"), solver, sdps);
    let mut k = 0;
    g.bench_function(name, |b| {
        b.iter(|| {
            k = (k + 1) % sdps.len();
            black_box(solver.solve(black_box(&sdps[k])).expect("solve"))
        })
    });
}

fn bench_group(c: &mut Criterion, label: &str, sdps: &[SdpProblem], chordal: bool) {
    let mut g = c.benchmark_group(format!("relax_order1_{label}"));
    bench_solver(&mut g, label, "native", &mut NativeIpm::default(), sdps);
    // Baselines of the same run: session 7's defaults (no centering rescue, refinement from
    // the first iteration), and the problem as given (neither reduction).
    let previous =
        IpmSettings { rescue_centering: false, refine_below: f64::MAX, ..IpmSettings::default() };
    bench_solver(&mut g, label, "native-previous", &mut NativeIpm::new(previous), sdps);
    let whole = IpmSettings {
        reduce_range: false,
        eliminate_leaves: false,
        eliminate_linear: false,
        ..IpmSettings::default()
    };
    bench_solver(&mut g, label, "native-whole", &mut NativeIpm::new(whole), sdps);
    if chordal {
        let mut ch = ChordalSolver { inner: NativeIpm::default(), options: Default::default() };
        bench_solver(&mut g, label, "native-chordal", &mut ch, sdps);
    }
    #[cfg(feature = "clarabel")]
    {
        g.sample_size(10);
        let mut cl = moment_relax::ClarabelBackend::default();
        bench_solver(&mut g, label, "clarabel", &mut cl, sdps);
    }
    g.finish();
}

fn relax(c: &mut Criterion) {
    let inst = instances();
    let p1: Vec<SdpProblem> = inst.iter().map(Projection::prop1).collect();
    let p2: Vec<SdpProblem> = inst.iter().map(Projection::prop2).collect();
    bench_group(c, "prop1_n25", &p1, false);
    bench_group(c, "prop2_n35", &p2, true);
    let mut g = c.benchmark_group("relax_build");
    g.bench_function("prop1_n25", |b| b.iter(|| black_box(inst[0].prop1())));
    g.finish();
}

criterion_group!(benches, relax);
criterion_main!(benches);
