//! Every bad-spec fixture in `tests/fixtures/bad/` is rejected with a message naming the file,
//! the field and (when the value has a place in the file) line:column; the messages are
//! snapshot-tested (`tests/suite/snapshots/suite__bad_specs__NAME.snap`).

use std::collections::BTreeSet;

use poekin::Robot;

/// Loads `tests/fixtures/bad/NAME.toml` by its relative path (the working directory of
/// integration tests is the package root), so messages do not depend on the machine.
fn message(name: &str) -> String {
    let path = format!("tests/fixtures/bad/{name}.toml");
    match Robot::from_file(&path) {
        Ok(_) => panic!("{path} was accepted"),
        Err(e) => {
            let msg = e.to_string();
            assert!(
                msg.starts_with(&format!("{path}:")),
                "message does not start with the file: {msg}"
            );
            assert!(
                !e.field.is_empty()
                    || msg.contains("syntax")
                    || matches!(e.kind, poekin_model::SpecErrorKind::Io(_)),
                "message names no field: {msg}"
            );
            assert!(
                e.location.is_some() || !e.field.is_empty(),
                "message has neither a place nor a field: {msg}"
            );
            msg
        }
    }
}

macro_rules! bad_specs {
    ($($name:ident),* $(,)?) => {
        $(
            #[test]
            fn $name() {
                insta::assert_snapshot!(stringify!($name), message(stringify!($name)));
            }
        )*

        const NAMES: &[&str] = &[$(stringify!($name)),*];
    };
}

bad_specs!(
    angle_expression_for_length,
    angle_expression_nan,
    angle_expression_overflow,
    bad_angle_expression,
    bad_angle_type,
    base_frame_name,
    dh_cycle,
    dh_pose_overflow,
    dh_row_kind_mismatches_screw,
    dh_row_mismatches_screw,
    dh_unknown_parent,
    duplicate_dh_row,
    duplicate_frame,
    duplicate_joint,
    duplicate_key,
    duplicate_screw,
    empty_drive,
    fixed_row_with_drive,
    format_version,
    frame_cycle,
    frame_named_jacobian,
    frames_differ_in_case,
    gain_too_large,
    gain_too_small,
    home_bad_bottom_row,
    home_det_minus_one,
    home_five_rows,
    home_not_orthonormal,
    home_row_too_long,
    home_translation_too_large,
    inf_gain,
    inf_value,
    invalid_name,
    invalid_robot_name,
    jointed_row_without_drive,
    joints_differ_in_case,
    length_too_large,
    limit_too_large,
    lower_ge_upper,
    missing_default_frame,
    missing_field,
    missing_format_version,
    name_too_long,
    nan_value,
    no_frames,
    no_joints,
    non_unit_omega,
    nonzero_pitch,
    not_utf8,
    omega_too_long,
    prismatic_non_unit_v,
    prismatic_with_omega,
    revolute_joint_driving_prismatic_screw,
    robot_keyword,
    screw_twice_on_path,
    screw_twice_via_parent,
    toml_syntax,
    transform_and_dh_parameters,
    transform_not_se3,
    transform_on_jointed_row,
    unknown_default_frame,
    unknown_joint_in_drive,
    unknown_key_in_dh_row,
    unknown_key_in_screw,
    unknown_key_top_level,
    unknown_parent_frame,
    unknown_screw_in_frame,
    unknown_table,
    unknown_variant,
    v_too_long,
    velocity_not_positive,
    wrong_array_length,
    wrong_type,
    wrong_type_in_home,
    zero_gain,
);

#[test]
fn every_fixture_has_a_test() {
    let on_disk: BTreeSet<String> = std::fs::read_dir("tests/fixtures/bad")
        .expect("tests/fixtures/bad")
        .map(|e| e.expect("dir entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    let tested: BTreeSet<String> = NAMES.iter().map(|s| s.to_string()).collect();
    assert_eq!(on_disk, tested);
}

/// Validation never panics: every prefix of the shipped specs, each spec with any one line
/// removed, and each spec with any one value replaced by a hostile one, either loads or is
/// rejected with a [`poekin::SpecError`].
#[test]
fn truncated_and_mutated_specs_never_panic() {
    const VALUES: &[&str] = &[
        "nan", "-inf", "0", "-1", "1e308", "\"x\"", "\"pi/0\"", "[]", "[0, 0]", "{}", "true",
    ];
    let mut rejected = 0;
    let mut total = 0;
    let mut generated = 0;
    let mut load = |text: &str| {
        total += 1;
        if Robot::from_source(text, "mutated.toml").is_err() {
            rejected += 1;
        }
    };
    for spec in ["psm-spec/psm.toml", "psm-spec/psm-classic.toml"] {
        let text = std::fs::read_to_string(spec).expect("shipped spec");
        for (i, _) in text.char_indices().step_by(9) {
            load(&text[..i]);
        }
        let lines: Vec<&str> = text.lines().collect();
        for skip in 0..lines.len() {
            let mut t = lines.clone();
            t.remove(skip);
            load(&t.join("\n"));
        }
        for (n, line) in lines.iter().enumerate() {
            let Some((key, _)) = line.split_once('=') else {
                continue;
            };
            for v in VALUES {
                let mut t = lines.clone();
                let changed = format!("{key}= {v}");
                t[n] = &changed;
                let text = t.join("\n");
                load(&text);
                // Numeric extremes that validation accepts must not break the later stages
                // either: code generation and the IK solver setup return errors, not panics.
                if ["1e308", "-1", "0"].contains(v)
                    && spec.ends_with("classic.toml")
                    && let Ok(robot) = Robot::from_source(&text, "mutated.toml")
                {
                    let _ = poekin_codegen::generate_to_string(&poekin_model::SpecSource::new(
                        "mutated.toml",
                        text.clone(),
                    ));
                    let _ = poekin::ik::Ik::for_robot(&robot, robot.model().default_frame);
                    generated += 1;
                }
            }
        }
    }
    eprintln!(
        "{rejected} of {total} mutated specs rejected, {generated} valid ones generated, none panicked"
    );
    assert!(rejected > total / 2);
}
