//! The solve loops do not allocate: the number of allocations of a solve does not grow with
//! its number of iterations (a counting global allocator; this test binary only).

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use poekin::ik::{DlsOptions, GdOptions, Ik, Method};

struct Counting;

thread_local! {
    /// Allocations made by this thread (the tests run in parallel threads).
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn allocs() -> usize {
    ALLOCS.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.with(|n| n.set(n.get() + 1));
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn iterations_do_not_allocate() {
    let robot = common::robot("psm-spec/psm.toml");
    let f = robot.frame(None).unwrap();
    let mut ik = Ik::for_robot(&robot, f).unwrap();
    // A target the solvers cannot reach (too deep), so that they iterate to the cap.
    let mut t = robot.fk(f, &[0.3, -0.2, 0.12, 0.7, 0.4, 0.5, 0.0]).unwrap();
    t[(2, 3)] -= 0.15;
    let count = |m: &Method, ik: &mut Ik<_>| {
        let before = allocs();
        let r = ik.solve(m, &t, None).unwrap();
        (allocs() - before, r.iterations)
    };
    let dls = |n| {
        Method::Dls(DlsOptions {
            max_iterations: n,
            restarts: 0,
            // Stop only at the cap.
            step_tolerance: 0.0,
            ..DlsOptions::dvrk()
        })
    };
    let (a1, i1) = count(&dls(2), &mut ik);
    let (a2, i2) = count(&dls(200), &mut ik);
    assert!(i2 > i1 + 100, "{i1} vs {i2}");
    assert_eq!(
        a1, a2,
        "DLS: {a1} allocations for {i1} iterations, {a2} for {i2}"
    );
    let gd = |n| {
        Method::GradientDescent(GdOptions {
            max_iterations: n,
            ..GdOptions::default()
        })
    };
    let (a1, i1) = count(&gd(2), &mut ik);
    let (a2, i2) = count(&gd(500), &mut ik);
    assert!(i2 > i1 + 100, "{i1} vs {i2}");
    assert_eq!(
        a1, a2,
        "GD: {a1} allocations for {i1} iterations, {a2} for {i2}"
    );
}

#[test]
fn closed_form_allocates_only_its_result() {
    for spec in ["psm-spec/psm-classic.toml", "psm-spec/psm.toml"] {
        let robot = common::robot(spec);
        let f = robot.frame(None).unwrap();
        let mut ik = Ik::for_robot(&robot, f).unwrap();
        let mut rng = common::Rng(77);
        let targets: Vec<_> = (0..50)
            .map(|_| robot.fk(f, &rng.q_within_limits(&robot)).unwrap())
            .collect();
        // The first solves size the reused buffers.
        for t in &targets {
            ik.solve(&Method::ClosedForm, t, None).unwrap();
        }
        for (n, t) in targets.iter().enumerate() {
            let before = allocs();
            let r = ik.solve(&Method::ClosedForm, t, None).unwrap();
            let made = allocs() - before;
            assert!(r.converged, "{spec} #{n}: {r:?}");
            assert_eq!(
                made, 1,
                "{spec} #{n}: {made} allocations (1 is the result's q)"
            );
        }
    }
}
