//! After construction, `CcSolver::solve`, `BigMSolver::solve` and `DenseQp::solve` do not
//! allocate, nor do `CcSolver::update` and `CcSolver::copy_problem_from` (checked with a
//! counting global allocator).
#![allow(unsafe_code)]

mod support;

use bnb_miqp::{BigMSolver, BnbSettings, CcProblem, CcSolver};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    // Per thread, so the tests of this file can run in parallel; const-initialized with
    // no destructor, so touching it never allocates.
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn allocations() -> usize {
    ALLOCS.with(Cell::get)
}

// SAFETY: forwards to the system allocator; only counts calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn solves_do_not_allocate() {
    let insts = support::load("pivot_projections_public.json");
    let mut solvers: Vec<CcSolver> =
        insts.iter().map(|i| CcSolver::new(&i.problem, BnbSettings::default()).unwrap()).collect();
    let mut bigm: Vec<BigMSolver> = insts
        .iter()
        .take(5)
        .map(|i| BigMSolver::new(&i.problem, i.big_m, BnbSettings::default()).unwrap())
        .collect();
    let zs: Vec<Vec<f64>> = insts.iter().map(|i| i.z.iter().map(|v| v + 0.01).collect()).collect();
    let before = allocations();
    for round in 0..3 {
        for ((s, inst), z) in solvers.iter_mut().zip(&insts).zip(&zs) {
            if round == 1 {
                s.reset_warm_start();
            }
            assert!(s.solve(&inst.z).unwrap().objective.is_finite());
            assert!(s.solve(z).unwrap().objective.is_finite());
        }
        for (b, inst) in bigm.iter_mut().zip(&insts) {
            assert!(b.solve(&inst.z).unwrap().objective.is_finite());
        }
    }
    assert_eq!(allocations() - before, 0, "a solve allocated");
}

#[test]
fn updates_do_not_allocate() {
    let insts = support::load("pivot_projections_public.json");
    // Two C3 settings: the previous mode only, and every heuristic (the LCP one re-detects
    // its structure on update).
    for settings in [
        BnbSettings { rounding_heuristic: false, lcp_heuristic: false, ..BnbSettings::default() },
        BnbSettings::default(),
    ] {
        let mut solver = CcSolver::new(&insts[0].problem, settings.clone()).unwrap();
        let mut other = CcSolver::new(&insts[0].problem, settings).unwrap();
        // Problems of the same shape (the public projections share n, m and the pairs);
        // one with a new weight so that the factor of U is redone.
        let mut problems: Vec<CcProblem> = insts.iter().map(|i| i.problem.clone()).collect();
        let mut scaled_u = problems[3].clone();
        scaled_u.u = &scaled_u.u * faer::Scale(2.0);
        problems.push(scaled_u);
        // Warm-up: the first U change allocates the spare factor.
        solver.update(&problems[problems.len() - 1]).unwrap();
        solver.update(&problems[0]).unwrap();
        let before = allocations();
        for (p, inst) in problems.iter().zip(insts.iter().cycle()) {
            solver.update(p).unwrap();
            assert!(solver.solve(&inst.z).unwrap().objective.is_finite());
            other.copy_problem_from(&solver).unwrap();
            assert!(other.solve(&inst.z).unwrap().objective.is_finite());
        }
        assert_eq!(allocations() - before, 0, "an update allocated");
    }
}
