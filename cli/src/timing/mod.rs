//! Timing of the evaluators for `poekin bench`: nanoseconds per call over a fixed seeded set
//! of configurations within the joint limits (`poekin::sample::within_limits`, as the
//! criterion benches and the callgrind example draw them), every row timed interleaved with
//! the others.
//!
//! This machine's speed drifts (a VM, up to 1.6x over minutes), so rows timed one after the
//! other, minutes apart, would divide by a libm floor measured at another speed. Instead each
//! row is a [`Case`] (one pass over the configurations), and [`run_interleaved`] runs one pass
//! of every case per round: a row and the floor are timed seconds apart, and each row's ratio
//! to the floor is taken within a round before the median over rounds.
//!
//! This module holds the cases' type and the runner; the cases of one call at a time are
//! built in `cases.rs`, the batch cases (per configuration) in `batch_rows.rs`, the generated
//! modules' cases in `generated.rs`.

use std::time::Instant;

use poekin::{Engine, JacobianKind, Robot};

mod batch_rows;
mod cases;
mod generated;

pub use batch_rows::classic_tool_tip_batch_cases;
pub(crate) use batch_rows::{batch_cases, batch_store_case};
pub(crate) use cases::scalar_case;
pub use cases::{
    closed_form_ik_case, closed_form_ik_generated_case, fast_sin_cos_case, model_cases,
    sin_cos_array_case, sin_cos_case, trig_angles,
};
pub use generated::generated_cases;

/// One benchmark row to time: a pass closure that makes `calls` calls of the function.
pub struct Case<'a> {
    /// runtime, dh, generated, simd_*, poekin_math, or libm for the trigonometry alone.
    pub engine: &'static str,
    /// fk, jacobian_space, fk_jacobian, ik_closed_form, sin_cos xK, ...
    pub function: String,
    /// Calls (or configurations, for a batch) per pass.
    pub calls: usize,
    /// What one of `calls` is.
    pub per: Per,
    /// One pass; boxed so that cases of different types share a list (one indirect call per
    /// pass, not per call).
    pub pass: Box<dyn FnMut() + 'a>,
}

/// What a [`Case`]'s time is per: one call of its function, or one configuration of a batch
/// (which a pass evaluates or stores all at once).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Per {
    /// One call.
    Call,
    /// One configuration of a batch.
    Configuration,
}

impl<'a> Case<'a> {
    /// A case of `calls` calls per `pass`.
    pub fn new(
        engine: &'static str,
        function: impl Into<String>,
        calls: usize,
        pass: impl FnMut() + 'a,
    ) -> Case<'a> {
        Case {
            engine,
            function: function.into(),
            calls,
            per: Per::Call,
            pass: Box::new(pass),
        }
    }

    /// The same case timed per configuration of a batch of `calls` configurations.
    pub fn per_configuration(self) -> Case<'a> {
        Case {
            per: Per::Configuration,
            ..self
        }
    }
}

impl std::fmt::Debug for Case<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Case")
            .field("engine", &self.engine)
            .field("function", &self.function)
            .field("calls", &self.calls)
            .finish_non_exhaustive()
    }
}

/// A row's times per call over the rounds of [`run_interleaved`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timing {
    /// Median over rounds of (pass time / calls per pass), ns.
    pub median_ns: f64,
    /// Fastest round, ns per call.
    pub min_ns: f64,
    /// This row's ns per call over the floor case's in the same round, over the rounds
    /// (dimensionless); `None` without a floor case.
    pub over_floor: Option<Spread>,
}

/// Median and quartiles of a per-round quantity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spread {
    /// First quartile over rounds.
    pub q1: f64,
    /// Median over rounds.
    pub median: f64,
    /// Third quartile over rounds.
    pub q3: f64,
}

/// One timed benchmark row.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The case's engine.
    pub engine: &'static str,
    /// The case's function.
    pub function: String,
    /// What its time is per.
    pub per: Per,
    /// Its timing.
    pub timing: Timing,
}

/// The value at fraction `p` of `sorted` (nearest rank; `p = 0.5` is the upper median,
/// `sorted[len / 2]`). `sorted` must not be empty.
fn quantile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

fn sorted(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    v
}

/// Times every case interleaved: one warm-up pass of each, then `passes` rounds (at least
/// one), each running every case's pass once in the order given. Rows in the cases' order;
/// `floor` is the index of the case the ratios divide by (in `poekin bench`, the libm
/// `sin_cos` calls of one FK).
pub fn run_interleaved(cases: Vec<Case<'_>>, passes: usize, floor: Option<usize>) -> Vec<Row> {
    let start = Instant::now();
    run_with_clock(cases, passes, floor, || start.elapsed().as_secs_f64() * 1e9)
}

/// [`run_interleaved`] with the clock `now` (ns since any fixed origin), so that tests can
/// inject one.
fn run_with_clock(
    mut cases: Vec<Case<'_>>,
    passes: usize,
    floor: Option<usize>,
    mut now: impl FnMut() -> f64,
) -> Vec<Row> {
    for case in &mut cases {
        (case.pass)();
    }
    let rounds = passes.max(1);
    // ns[case][round], ns per call.
    let mut ns: Vec<Vec<f64>> = vec![Vec::with_capacity(rounds); cases.len()];
    for _ in 0..rounds {
        for (case, ns) in cases.iter_mut().zip(&mut ns) {
            let t0 = now();
            (case.pass)();
            ns.push((now() - t0) / case.calls.max(1) as f64);
        }
    }
    let floor_ns = floor.and_then(|i| ns.get(i));
    cases
        .iter()
        .zip(&ns)
        .map(|(case, ns)| {
            let over_floor = floor_ns.map(|f| {
                let r = sorted(ns.iter().zip(f).map(|(x, f)| x / f).collect());
                Spread {
                    q1: quantile(&r, 0.25),
                    median: quantile(&r, 0.5),
                    q3: quantile(&r, 0.75),
                }
            });
            let t = sorted(ns.clone());
            Row {
                engine: case.engine,
                function: case.function.clone(),
                per: case.per,
                timing: Timing {
                    median_ns: quantile(&t, 0.5),
                    min_ns: t[0],
                    over_floor,
                },
            }
        })
        .collect()
}

/// Checks a frame and q set once, so that benchmarks time valid work only.
pub fn validate(robot: &Robot, frame: usize, qs: &[Vec<f64>]) -> Result<(), poekin::EvalError> {
    for q in qs.iter().take(1) {
        robot.jacobian_with(Engine::Poe, JacobianKind::Space, frame, q)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::{Cell, RefCell};
    use std::hint::black_box;
    use std::rc::Rc;

    /// A case whose passes advance the fake clock `clock` by `ns_per_call[k] * calls` in its
    /// k-th pass (the warm-up first).
    fn scripted<'a>(
        name: &'static str,
        calls: usize,
        ns_per_call: &'a [f64],
        clock: &'a Cell<f64>,
        log: &'a RefCell<Vec<&'static str>>,
    ) -> Case<'a> {
        let mut k = 0;
        Case::new(name, name, calls, move || {
            clock.set(clock.get() + ns_per_call[k] * calls as f64);
            k += 1;
            log.borrow_mut().push(name);
        })
    }

    /// Every case runs once to warm up, then once per round in the order given, and the
    /// warm-up is not timed.
    #[test]
    fn cases_run_warm_up_then_rounds_in_order() {
        let clock = Cell::new(0.0);
        let log = RefCell::new(Vec::new());
        let script = [1e6, 1.0, 2.0, 3.0];
        let cases = vec![
            scripted("a", 3, &script, &clock, &log),
            scripted("b", 1, &script, &clock, &log),
            scripted("c", 7, &script, &clock, &log),
        ];
        let rows = run_with_clock(cases, 3, None, || clock.get());
        assert_eq!(log.borrow().len(), 3 * (1 + 3));
        assert!(
            log.borrow().chunks(3).all(|round| round == ["a", "b", "c"]),
            "{:?}",
            log.borrow()
        );
        for (row, name) in rows.iter().zip(["a", "b", "c"]) {
            assert_eq!((row.engine, row.function.as_str()), (name, name));
            // ns per call whatever the calls per pass; the warm-up's 1e6 is not among them.
            assert_eq!(row.timing.median_ns, 2.0);
            assert_eq!(row.timing.min_ns, 1.0);
            assert_eq!(row.timing.over_floor, None);
        }
        // `passes` 0 still times one round.
        let log = RefCell::new(Vec::new());
        let cases = vec![scripted("a", 1, &script, &clock, &log)];
        let rows = run_with_clock(cases, 0, Some(0), || clock.get());
        assert_eq!(log.borrow().len(), 2);
        assert_eq!(rows[0].timing.median_ns, 1.0);
    }

    /// The ratio is the median over rounds of the ratio within each round, not the ratio of
    /// the medians: a machine whose speed drifts between rounds moves a row and the floor
    /// alike within a round.
    #[test]
    fn ratio_is_the_median_of_per_round_ratios() {
        let clock = Cell::new(0.0);
        let log = RefCell::new(Vec::new());
        // Warm-up first (not timed), then five rounds.
        let floor = [99.0, 1.0, 2.0, 4.0, 1.0, 2.0];
        let row = [99.0, 3.0, 2.0, 12.0, 5.0, 1.0];
        let cases = vec![
            scripted("row", 2, &row, &clock, &log),
            scripted("floor", 5, &floor, &clock, &log),
        ];
        let rows = run_with_clock(cases, 5, Some(1), || clock.get());
        // Per-round ratios 3, 1, 3, 5, 0.5: sorted 0.5, 1, 3, 3, 5.
        let t = rows[0].timing;
        assert_eq!(
            t.over_floor,
            Some(Spread {
                q1: 1.0,
                median: 3.0,
                q3: 3.0
            })
        );
        // The medians alone (3 and 2) would give 1.5.
        assert_eq!((t.median_ns, t.min_ns), (3.0, 1.0));
        let f = rows[1].timing;
        assert_eq!((f.median_ns, f.min_ns), (2.0, 1.0));
        assert_eq!(
            f.over_floor,
            Some(Spread {
                q1: 1.0,
                median: 1.0,
                q3: 1.0
            })
        );
    }

    /// On the real clock, a case doing a thousand times the work of the floor per call has
    /// the larger ratio, and the floor's own ratio is 1 (an ordering, not a time threshold).
    #[test]
    fn real_clock_orders_cases_by_work() {
        let spin = |iterations: u64| {
            move || {
                let mut x = 0u64;
                for i in 0..iterations {
                    x = black_box(x.wrapping_add(i));
                }
                black_box(x);
            }
        };
        let runs = Rc::new(Cell::new(0));
        let counted = runs.clone();
        let heavy = spin(20_000);
        let cases = vec![
            Case::new("heavy", "spin", 1, move || {
                counted.set(counted.get() + 1);
                heavy()
            }),
            Case::new("light", "spin", 1, spin(20)),
        ];
        let rows = run_interleaved(cases, 7, Some(1));
        assert_eq!(runs.get(), 1 + 7);
        let ratio = |i: usize| rows[i].timing.over_floor.expect("floor").median;
        assert!(ratio(0) > ratio(1), "{rows:?}");
        assert_eq!(ratio(1), 1.0);
    }
}
