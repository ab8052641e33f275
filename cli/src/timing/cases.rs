//! The cases of the evaluators one call at a time: the runtime and DH models, the libm and
//! `poekin_math` sin/cos floors, closed-form IK and the generated scalar functions.

use std::hint::black_box;

use super::{Case, Per};
use poekin::{Engine, Kinematics, Robot};

/// FK, space Jacobian and fused FK + Jacobian of `frame` by the runtime PoE engine (engine
/// `runtime`, as `--engine runtime` names it) and the DH engine (`dh`, frames with a DH row),
/// each through its allocation-free [`Kinematics`].
pub fn model_cases<'a>(robot: &'a Robot, frame: usize, qs: &'a [Vec<f64>]) -> Vec<Case<'a>> {
    let mut cases = Vec::new();
    for (name, engine) in [("runtime", Engine::Poe), ("dh", Engine::Dh)] {
        let kin = || robot.kinematics(engine, frame);
        let (Ok(k1), Ok(k2), Ok(k3)) = (kin(), kin(), kin()) else {
            continue;
        };
        let n = qs.len();
        let mut j2 = vec![[0.0; 6]; k2.dof()];
        let mut j3 = j2.clone();
        cases.push(Case::new(name, "fk", n, move || {
            qs.iter().for_each(|q| {
                black_box(k1.fk(black_box(q)));
            })
        }));
        // The fused call with the pose dropped: no engine computes the Jacobian alone.
        cases.push(Case::new(name, "jacobian_space", n, move || {
            qs.iter().for_each(|q| {
                k2.fk_jacobian(black_box(q), &mut j2);
                black_box(&j2);
            })
        }));
        cases.push(Case::new(name, "fk_jacobian", n, move || {
            qs.iter().for_each(|q| {
                black_box(k3.fk_jacobian(black_box(q), &mut j3));
                black_box(&j3);
            })
        }));
    }
    cases
}

/// The distinct revolute angles the generated FK of `frame` takes the sine and cosine of, at
/// each configuration ([`poekin_model::ir::fold::trig_angles`]).
pub fn trig_angles(robot: &Robot, frame: usize, qs: &[Vec<f64>]) -> Vec<Vec<f64>> {
    poekin_model::ir::fold::trig_angles(robot.model(), frame, qs)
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
    let ik = poekin::ik::Ik::for_robot(robot, frame).ok()?;
    ik.closed_form().ok()?;
    ik_case("runtime", ik, robot, frame, qs)
}

/// [`closed_form_ik_case`] over the compiled-in generated kinematics (the fast path of
/// [`poekin::ik::Ik::for_generated`]; `compiled` must be the code generated from the spec
/// `robot` was loaded from), engine `generated`.
pub fn closed_form_ik_generated_case(
    robot: &Robot,
    frame: usize,
    qs: &[Vec<f64>],
    compiled: &'static poekin::generated::Compiled,
) -> Option<Case<'static>> {
    let kin = poekin::kinematics::GeneratedKinematics::new(compiled, frame)?;
    let ik = poekin::ik::Ik::for_model(robot, frame, kin);
    ik.closed_form().ok()?;
    ik_case("generated", ik, robot, frame, qs)
}

/// The case solving, by `ik`'s closed form, for the FK pose of each of `qs`.
fn ik_case<K: Kinematics + 'static>(
    engine: &'static str,
    mut ik: poekin::ik::Ik<K>,
    robot: &Robot,
    frame: usize,
    qs: &[Vec<f64>],
) -> Option<Case<'static>> {
    let targets: Vec<nalgebra::Matrix4<f64>> = qs
        .iter()
        .map(|q| robot.fk(frame, q))
        .collect::<Result<_, _>>()
        .ok()?;
    let method = poekin::ik::Method::ClosedForm;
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
