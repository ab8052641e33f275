//! Timing of the evaluators for `poekin bench`: nanoseconds per call over a fixed seeded set
//! of configurations within the joint limits ([`configurations`], [`trig_angles`], which the
//! criterion benches and the callgrind example use too), every row timed interleaved with
//! the others.
//!
//! This machine's speed drifts (a VM, up to 1.6x over minutes), so rows timed one after the
//! other, minutes apart, would divide by a libm floor measured at another speed. Instead each
//! row is a [`Case`] (one pass over the configurations), and [`run_interleaved`] runs one pass
//! of every case per round: a row and the floor are timed seconds apart, and each row's ratio
//! to the floor is taken within a round before the median over rounds.

use std::hint::black_box;
use std::time::Instant;

use crate::rng::SplitMix64;
use crate::{Engine, JacobianKind, Robot, dh_eval, poe};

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

/// SplitMix64 configurations within the limits: the fixed benchmark set for a seed.
pub fn configurations(robot: &Robot, count: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = SplitMix64(seed);
    let (lower, upper): (Vec<f64>, Vec<f64>) = robot
        .model()
        .joints
        .iter()
        .map(|j| (j.lower, j.upper))
        .unzip();
    (0..count)
        .map(|_| {
            let mut q = vec![0.0; lower.len()];
            rng.fill_within(&lower, &upper, &mut q);
            q
        })
        .collect()
}

/// Checks a frame and q set once, so that benchmarks time valid work only.
pub fn validate(robot: &Robot, frame: usize, qs: &[Vec<f64>]) -> Result<(), crate::EvalError> {
    for q in qs.iter().take(1) {
        robot.jacobian_with(Engine::Runtime, JacobianKind::Space, frame, q)?;
    }
    Ok(())
}

/// FK, space Jacobian and fused FK + Jacobian of `frame` by the runtime and DH evaluators.
pub fn model_cases<'a>(robot: &'a Robot, frame: usize, qs: &'a [Vec<f64>]) -> Vec<Case<'a>> {
    let m = robot.model();
    let n = qs.len();
    let mut cases = vec![
        Case::new("runtime", "fk", n, move || {
            qs.iter().for_each(|q| {
                black_box(poe::fk_space(m, frame, black_box(q)));
            })
        }),
        Case::new("runtime", "jacobian_space", n, move || {
            qs.iter().for_each(|q| {
                black_box(poe::fk_jacobian_space(m, frame, black_box(q)).1);
            })
        }),
        Case::new("runtime", "fk_jacobian", n, move || {
            qs.iter().for_each(|q| {
                black_box(poe::fk_jacobian_space(m, frame, black_box(q)));
            })
        }),
    ];
    if let Some(row) =
        m.dh.as_ref()
            .and_then(|d| d.row_index(&m.frames[frame].name))
    {
        cases.push(Case::new("dh", "fk", n, move || {
            qs.iter().for_each(|q| {
                black_box(dh_eval::fk(m, row, black_box(q)));
            })
        }));
        cases.push(Case::new("dh", "jacobian_space", n, move || {
            qs.iter().for_each(|q| {
                black_box(dh_eval::fk_jacobian_space(m, row, black_box(q)).1);
            })
        }));
        cases.push(Case::new("dh", "fk_jacobian", n, move || {
            qs.iter().for_each(|q| {
                black_box(dh_eval::fk_jacobian_space(m, row, black_box(q)));
            })
        }));
    }
    cases
}

/// The distinct revolute angles the generated FK of `frame` takes the sine and cosine of
/// (theta and -theta count once), evaluated at each configuration.
pub fn trig_angles(robot: &Robot, frame: usize, qs: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let m = robot.model();
    let chain = poekin_codegen::fold::chain(m, frame);
    let mut keys: Vec<&poekin_codegen::fold::Link> = Vec::new();
    for l in chain
        .iter()
        .filter(|l| l.kind == poekin_codegen::model::JointKind::Revolute)
    {
        let same = |a: &poekin_codegen::fold::Link| {
            let pos = a.drive == l.drive && a.offset == l.offset;
            let neg = a.drive.len() == l.drive.len()
                && a.drive
                    .iter()
                    .zip(&l.drive)
                    .all(|(x, y)| x.joint == y.joint && x.gain == -y.gain)
                && a.offset == -l.offset;
            pos || neg
        };
        if !keys.iter().any(|k| same(k)) {
            keys.push(l);
        }
    }
    qs.iter()
        .map(|q| {
            keys.iter()
                .map(|l| {
                    l.drive
                        .iter()
                        .fold(l.offset, |acc, g| acc + g.gain * q[g.joint])
                })
                .collect()
        })
        .collect()
}

/// The cost of the generated FK's `sin_cos` calls alone: libm `sin_cos` of each distinct
/// angle ([`trig_angles`], one entry per configuration), engine `libm`, function
/// `sin_cos xK`. The floor of `poekin bench`'s ratios.
pub fn sin_cos_case(angles: &[Vec<f64>]) -> Case<'_> {
    let k = angles.first().map_or(0, Vec::len);
    Case::new("libm", format!("sin_cos x{k}"), angles.len(), move || {
        for a in angles {
            for &x in a {
                black_box(black_box(x).sin_cos());
            }
        }
    })
}

/// The same angles as [`sin_cos_case`] through `poekin_math::sin_cos`, the fused sin/cos the
/// generated code calls.
pub fn fast_sin_cos_case(angles: &[Vec<f64>]) -> Case<'_> {
    let k = angles.first().map_or(0, Vec::len);
    Case::new(
        "poekin_math",
        format!("sin_cos x{k}"),
        angles.len(),
        move || {
            for a in angles {
                for &x in a {
                    black_box(poekin_math::sin_cos(black_box(x)));
                }
            }
        },
    )
}

/// The same angles as [`sin_cos_case`] in the one `poekin_math::SinCos::sin_cos_array` call
/// the generated code makes, so the fastest array kernel of the CPU; `None` above 8 angles.
pub fn sin_cos_array_case(angles: &[Vec<f64>]) -> Option<Case<'static>> {
    let k = angles.first().map_or(0, Vec::len);
    let pass = match k {
        1 => array_pass::<1>(angles),
        2 => array_pass::<2>(angles),
        3 => array_pass::<3>(angles),
        4 => array_pass::<4>(angles),
        5 => array_pass::<5>(angles),
        6 => array_pass::<6>(angles),
        7 => array_pass::<7>(angles),
        8 => array_pass::<8>(angles),
        _ => return None,
    };
    Some(Case {
        engine: "poekin_math",
        function: format!("sin_cos_array x{k}"),
        calls: angles.len(),
        per: Per::Call,
        pass,
    })
}

fn array_pass<const L: usize>(angles: &[Vec<f64>]) -> Box<dyn FnMut()> {
    let arrays: Vec<[f64; L]> = angles
        .iter()
        .map(|a| {
            let mut x = [0.0; L];
            x[..a.len()].copy_from_slice(a);
            x
        })
        .collect();
    Box::new(move || {
        for &x in &arrays {
            black_box(<f64 as poekin_math::SinCos>::sin_cos_array(black_box(x)));
        }
    })
}

/// Closed-form IK of `frame` (runtime evaluator) for the pose of each configuration, per
/// solve; `None` when the robot has no closed form for that frame.
pub fn closed_form_ik_case(robot: &Robot, frame: usize, qs: &[Vec<f64>]) -> Option<Case<'static>> {
    let ik = crate::ik::Ik::for_robot(robot, frame).ok()?;
    ik.closed_form().ok()?;
    ik_case("runtime", ik, robot, frame, qs)
}

/// [`closed_form_ik_case`] over the compiled-in generated kinematics (the fast path of
/// [`crate::ik::Ik::for_generated`]; `compiled` must be the code generated from the spec
/// `robot` was loaded from), engine `generated`.
pub fn closed_form_ik_generated_case(
    robot: &Robot,
    frame: usize,
    qs: &[Vec<f64>],
    compiled: &'static crate::generated::Compiled,
) -> Option<Case<'static>> {
    let kin = crate::ik::GeneratedKinematics::new(compiled, frame)?;
    let ik = crate::ik::Ik::for_model(robot, frame, kin);
    ik.closed_form().ok()?;
    ik_case("generated", ik, robot, frame, qs)
}

/// The case solving, by `ik`'s closed form, for the FK pose of each of `qs`.
fn ik_case<K: crate::ik::Kinematics + 'static>(
    engine: &'static str,
    mut ik: crate::ik::Ik<K>,
    robot: &Robot,
    frame: usize,
    qs: &[Vec<f64>],
) -> Option<Case<'static>> {
    let targets: Vec<nalgebra::Matrix4<f64>> = qs
        .iter()
        .map(|q| robot.fk(frame, q))
        .collect::<Result<_, _>>()
        .ok()?;
    let method = crate::ik::Method::ClosedForm;
    Some(Case::new(
        engine,
        "ik_closed_form",
        targets.len(),
        move || {
            for t in &targets {
                let _ = black_box(ik.solve(&method, black_box(t), None));
            }
        },
    ))
}

/// A scalar generated function over every configuration of `arrays`: `call` is one call
/// (it black-boxes its result), inlined into the pass.
pub(crate) fn scalar_case<'a, const N: usize>(
    engine: &'static str,
    function: &'static str,
    arrays: std::rc::Rc<Vec<[f64; N]>>,
    call: impl Fn(&[f64; N]) + 'a,
) -> Case<'a> {
    Case::new(engine, function, arrays.len(), move || {
        arrays.iter().for_each(|q| call(black_box(q)))
    })
}

/// The output buffers of the batch cases (poses, space Jacobians), shared by them (they run
/// one at a time).
type BatchOut<const N: usize> = std::rc::Rc<std::cell::RefCell<BatchOutPair<N>>>;

/// What a [`BatchOut`] holds.
type BatchOutPair<const N: usize> = (
    Vec<nalgebra::Matrix4<f64>>,
    Vec<nalgebra::SMatrix<f64, 6, N>>,
);

thread_local! {
    /// The [`BatchOut`] that the last [`batch_out`] call made.
    static LAST_BATCH_OUT: std::cell::RefCell<Option<std::rc::Rc<dyn std::any::Any>>> =
        const { std::cell::RefCell::new(None) };
}

/// Output buffers for `n` configurations of `N` joints: the ones made last on this thread if
/// they have that size, else new ones (kept on the thread until a bench of another size
/// replaces them). Every batch row of one `poekin bench` (by-index and frame-function rows,
/// the `memory` row) then writes the same buffers, as a caller who reuses them would. With a
/// set per group of rows, a pass found its outputs evicted by the other sets' passes of the
/// round and paid for fetching every line back.
fn batch_out<const N: usize>(n: usize) -> BatchOut<N> {
    LAST_BATCH_OUT.with_borrow_mut(|last| {
        if let Some(out) = last
            .clone()
            .and_then(|a| a.downcast::<std::cell::RefCell<BatchOutPair<N>>>().ok())
            && out.borrow().0.len() == n
        {
            return out;
        }
        let out: BatchOut<N> = std::rc::Rc::new(std::cell::RefCell::new((
            vec![nalgebra::Matrix4::zeros(); n],
            vec![nalgebra::SMatrix::zeros(); n],
        )));
        *last = Some(out.clone());
        out
    })
}

/// The batch rows of one frame, ns per configuration of a batch of all `arrays` per pass:
/// `fk` and `fk_jacobian` through the closure API ([`crate::batch::fk_batch`],
/// [`crate::batch::Kernel::selected`], four lanes), engine `engines[0]`, then `frame`
/// through the frame API a default build uses ([`crate::batch::fk_batch_frame`],
/// [`crate::batch::Kernel::selected_for_frames`]: eight lanes on an AVX-512 CPU), engine
/// `engines[1]`. The closures are `Copy` so that each pass takes them by value, as a caller
/// of the batch API would (their `#[inline(always)]` then reaches the batch loop).
pub(crate) fn batch_cases<'a, const N: usize>(
    engines: [&'static str; 2],
    arrays: std::rc::Rc<Vec<[f64; N]>>,
    fk: impl Fn(&[crate::batch::F64x4; N]) -> nalgebra::Matrix4<crate::batch::F64x4> + Copy + 'a,
    fk_jacobian: impl Fn(
        &[crate::batch::F64x4; N],
    ) -> (
        nalgebra::Matrix4<crate::batch::F64x4>,
        nalgebra::SMatrix<crate::batch::F64x4, 6, N>,
    ) + Copy
    + 'a,
    frame: impl crate::batch::Frame<N> + 'a,
) -> Vec<Case<'a>> {
    use crate::batch;
    use std::rc::Rc;
    let n = arrays.len();
    let out = batch_out::<N>(n);
    let frame = Rc::new(frame);
    let (a1, a2, a3, a4) = (arrays.clone(), arrays.clone(), arrays.clone(), arrays);
    let (o1, o2, o3, o4) = (out.clone(), out.clone(), out.clone(), out);
    let f3 = frame.clone();
    vec![
        Case::new(engines[0], "fk", n, move || {
            let (poses, _) = &mut *o1.borrow_mut();
            let _ = batch::fk_batch(fk, black_box(&a1[..]), poses);
            black_box(poses);
        })
        .per_configuration(),
        Case::new(engines[0], "fk_jacobian", n, move || {
            let (poses, jacobians) = &mut *o2.borrow_mut();
            let _ = batch::fk_jacobian_batch(fk_jacobian, black_box(&a2[..]), poses, jacobians);
            black_box(jacobians);
        })
        .per_configuration(),
        Case::new(engines[1], "fk", n, move || {
            let (poses, _) = &mut *o3.borrow_mut();
            let _ = batch::fk_batch_frame(&*f3, black_box(&a3[..]), poses);
            black_box(poses);
        })
        .per_configuration(),
        Case::new(engines[1], "fk_jacobian", n, move || {
            let (poses, jacobians) = &mut *o4.borrow_mut();
            let _ = batch::fk_jacobian_batch_frame(&*frame, black_box(&a4[..]), poses, jacobians);
            black_box(jacobians);
        })
        .per_configuration(),
    ]
}

/// The memory floor of the batch rows' FK + Jacobian: a pass writes what
/// [`crate::batch::fk_jacobian_batch`] writes (a pose and a 6 x N Jacobian per
/// configuration, into buffers of their size) as zeros with libc's `memset`, and computes
/// nothing else; ns per configuration, engine `memory`, function
/// `store fk_jacobian`. Outputs larger than the core's L2 cache (10 000 configurations of
/// the classic PSM write 4.2 MB) cost the batch rows these stores as well.
pub(crate) fn batch_store_case<const N: usize>(n: usize) -> Case<'static> {
    let out = batch_out::<N>(n);
    Case::new("memory", "store fk_jacobian", n, move || {
        let (poses, jacobians) = &mut *out.borrow_mut();
        // SAFETY: both are plain f64 matrices, valid as all-zero bytes, and `n` long.
        // `write_bytes` is a libc `memset` (vector stores chosen for the CPU); a `fill` loop
        // had been compiled to 16-byte stores.
        unsafe {
            std::ptr::write_bytes(black_box(poses.as_mut_ptr()), 0, n);
            std::ptr::write_bytes(black_box(jacobians.as_mut_ptr()), 0, n);
        }
        black_box((poses, jacobians));
    })
    .per_configuration()
}

/// The batch of the classic PSM's `tool_tip` through its own frame functions, in
/// `#[inline(always)]` closures and `batch_frame!` (the forms that the SIMD builds of the
/// batch loop inline; the by-index dispatcher of [`crate::generated::Compiled::bench`]'s
/// batch rows is not inlined and runs the baseline build): `batch_cases` with engines
/// `simd_x4_fn` and `simd_frame_fn`. Empty for any other robot or frame.
pub fn classic_tool_tip_batch_cases(
    robot: &Robot,
    frame: usize,
    qs: &[Vec<f64>],
) -> Vec<Case<'static>> {
    use crate::batch::F64x4;
    use crate::generated::psm_classic as g;
    let m = robot.model();
    if m.robot != g::ROBOT || m.frames[frame].name != "tool_tip" {
        return Vec::new();
    }
    let Ok(arrays) = qs
        .iter()
        .map(|q| <[f64; g::N]>::try_from(q.as_slice()))
        .collect::<Result<Vec<_>, _>>()
    else {
        return Vec::new();
    };
    batch_cases(
        ["simd_x4_fn", "simd_frame_fn"],
        std::rc::Rc::new(arrays),
        #[inline(always)]
        |q: &[F64x4; g::N]| g::fk_tool_tip(q),
        #[inline(always)]
        |q: &[F64x4; g::N]| g::fk_jacobian_tool_tip(q),
        crate::batch_frame!(g::N, g::fk_tool_tip, g::fk_jacobian_tool_tip),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::{Cell, RefCell};
    use std::rc::Rc;

    /// A case is per call unless made per configuration, and its row says which.
    #[test]
    fn rows_say_what_their_time_is_per() {
        let cases = vec![Case::new("a", "f", 1, || ()), batch_store_case::<6>(3)];
        assert_eq!(cases[1].per, Per::Configuration);
        let rows = run_interleaved(cases, 1, None);
        let per: Vec<Per> = rows.iter().map(|r| r.per).collect();
        assert_eq!(per, [Per::Call, Per::Configuration]);
    }

    /// The batch rows of one bench share their output buffers; another size gets its own.
    #[test]
    fn batch_rows_share_their_outputs() {
        let (a, b) = (batch_out::<6>(5), batch_out::<6>(5));
        assert!(Rc::ptr_eq(&a, &b));
        assert_eq!((a.borrow().0.len(), a.borrow().1.len()), (5, 5));
        let c = batch_out::<6>(7);
        assert!(!Rc::ptr_eq(&a, &c));
        assert_eq!(c.borrow().1.len(), 7);
        // Another joint count: other buffers, whatever the length.
        assert_eq!(batch_out::<7>(7).borrow().1.len(), 7);
        assert!(Rc::ptr_eq(&batch_out::<7>(7), &batch_out::<7>(7)));
    }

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
