//! The solve loops do not allocate: the number of allocations of a solve does not grow with
//! its number of iterations (a counting global allocator; this test binary only).

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use poekin::ik::{DlsOptions, GdOptions, Ik, Method};

struct Counting;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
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
        let before = ALLOCS.load(Ordering::Relaxed);
        let r = ik.solve(m, &t, None).unwrap();
        (ALLOCS.load(Ordering::Relaxed) - before, r.iterations)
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
