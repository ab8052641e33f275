//! `poekin dynamics SPEC --csv DATA.csv`: a whole trajectory at once. The header names the
//! columns `q.<joint>`, `qd.<joint>`, `qdd.<joint>` (a unit in brackets after the name is
//! allowed, as `poekin excite --csv` writes it) and optionally `t`; a joint of the spec's
//! `[dynamics.coupling]` may be given by its measured coordinate instead (`q.wrist_pitch`,
//! as `excite --csv` writes the PSM in the robot's joint space), converted to the model's
//! joints through the coupling. Out: one row per input row, `t` as given and the quantity per
//! model joint.

use std::io::Write as _;

use poekin::dynamics::DynamicModel;
use poekin_model::spec::JointKind;

use super::What;
use crate::csv_out::Table;

/// Most rows of one file (the output is built in memory).
const MAX_ROWS: usize = 1_000_000;

/// The columns of one prefix (`q`, `qd` or `qdd`): per model joint, its column and whether it
/// holds the joint's measured coordinate; `measured` when the coupled joints are so given.
struct Prefix {
    columns: Vec<(usize, bool)>,
    measured: bool,
}

/// The result's CSV for the trajectory read from `input` (the file `file`), row by row.
pub(crate) fn run(
    model: &poekin::Model,
    d: &DynamicModel,
    what: What,
    file: &str,
    input: impl std::io::Read,
) -> Result<String, String> {
    let key = match what {
        What::Tau | What::Gravity | What::Coriolis => what.key(),
        other => {
            return Err(format!(
                "--csv writes one vector per row: --what tau, gravity or coriolis, not {}",
                other.key().replace('_', "-")
            ));
        }
    };
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_reader(input);
    let header = reader
        .headers()
        .map_err(|e| format!("{file}: cannot read the header: {e}"))?
        .clone();
    let joints: Vec<&str> = model.joints.iter().map(|j| j.name.as_str()).collect();
    let n = joints.len();
    let coupling = d.coupling();
    let mut time = None;
    // Per prefix and model joint: (column, whether it is the measured coordinate).
    let mut found: Vec<Vec<Option<(usize, bool)>>> = vec![vec![None; n]; 3];
    let prefixes = ["q", "qd", "qdd"];
    let mut unknown = Vec::new();
    for (col, field) in header.iter().enumerate() {
        let name = field.split(" [").next().unwrap_or("").trim();
        if name == "t" {
            time = Some(col);
            continue;
        }
        let Some((prefix, joint)) = name.split_once('.') else {
            unknown.push(field.to_string());
            continue;
        };
        let Some(p) = prefixes.iter().position(|x| *x == prefix) else {
            unknown.push(field.to_string());
            continue;
        };
        let (j, measured) = if let Some(j) = joints.iter().position(|x| *x == joint) {
            (j, false)
        } else if let Some(k) = coupling.and_then(|c| c.measured.iter().position(|m| m == joint)) {
            (
                coupling.expect("found a measured name in it").joints[k],
                true,
            )
        } else {
            unknown.push(field.to_string());
            continue;
        };
        if found[p][j].replace((col, measured)).is_some() {
            return Err(format!(
                "{file}: line 1: joint {} has two {prefix} columns (give the model joint or its measured coordinate, once)",
                joints[j]
            ));
        }
    }
    if !unknown.is_empty() {
        return Err(format!(
            "{file}: line 1: unknown columns {unknown:?}; expected t and q.<joint>, qd.<joint>, qdd.<joint> with the joints {joints:?}{}",
            coupling.map_or(String::new(), |c| format!(
                " or the measured {:?}",
                c.measured
            ))
        ));
    }
    let needed: Vec<usize> = what
        .inputs()
        .iter()
        .map(|x| {
            prefixes
                .iter()
                .position(|p| p == x)
                .expect("an input prefix")
        })
        .collect();
    let mut plan = Vec::new();
    for &p in &needed {
        let mut columns = Vec::with_capacity(n);
        for (j, slot) in found[p].iter().enumerate() {
            let Some(column) = slot else {
                return Err(format!(
                    "{file}: line 1: no column {}.{} (--what {} takes {})",
                    prefixes[p],
                    joints[j],
                    what.key().replace('_', "-"),
                    what.inputs().join(", ")
                ));
            };
            columns.push(*column);
        }
        let measured = columns.iter().filter(|c| c.1).count();
        let coupled = coupling.map_or(0, |c| c.joints.len());
        if measured != 0 && measured != coupled {
            return Err(format!(
                "{file}: line 1: the coupled joints' {} columns mix measured and model coordinates; give all of them one way",
                prefixes[p]
            ));
        }
        plan.push(Prefix {
            columns,
            measured: measured != 0,
        });
    }
    let unused: Vec<&str> = (0..3)
        .filter(|p| !needed.contains(p) && found[*p].iter().any(Option::is_some))
        .map(|p| prefixes[p])
        .collect();
    if !unused.is_empty() {
        // Said, not dropped silently: a trajectory file has them all, gravity needs q only.
        let _ = writeln!(
            std::io::stderr(),
            "note: {file}: the {} columns are not used by --what {}",
            unused.join(", "),
            what.key().replace('_', "-")
        );
    }
    let mut out = Table::new();
    if time.is_some() {
        out.field("t [s]");
    }
    for (j, joint) in joints.iter().enumerate() {
        let unit = match model.joints[j].kind {
            JointKind::Revolute => "N m",
            JointKind::Prismatic => "N",
        };
        out.field(format_args!("{key}.{joint} [{unit}]"));
    }
    out.end_row();
    let mut values = vec![vec![0.0; n]; plan.len()];
    let mut record = csv::StringRecord::new();
    let mut rows = 0;
    loop {
        match reader.read_record(&mut record) {
            Ok(false) => break,
            Ok(true) => {}
            Err(e) => {
                let line = e.position().map_or(reader.position().line(), |p| p.line());
                return Err(match e.kind() {
                    csv::ErrorKind::UnequalLengths {
                        expected_len, len, ..
                    } => {
                        format!("{file}: line {line}: {len} fields, the header has {expected_len}")
                    }
                    _ => format!("{file}: line {line}: {e}"),
                });
            }
        }
        let line = record.position().map_or(0, |p| p.line());
        rows += 1;
        if rows > MAX_ROWS {
            return Err(format!("{file}: more than {MAX_ROWS} rows"));
        }
        let number = |col: usize| -> Result<f64, String> {
            let text = record.get(col).unwrap_or("");
            match text.parse::<f64>() {
                Ok(x) if x.is_finite() => Ok(x),
                _ => Err(format!(
                    "{file}: line {line}: column {} ({}): {text:?} is not a finite number",
                    col + 1,
                    &header[col]
                )),
            }
        };
        for (p, v) in plan.iter().zip(values.iter_mut()) {
            for (j, &(col, _)) in p.columns.iter().enumerate() {
                v[j] = number(col)?;
            }
            if p.measured {
                let model = d
                    .joints_from_measured(v)
                    .map_err(|e| format!("{file}: line {line}: {e}"))?;
                v.copy_from_slice(model.as_slice());
            }
        }
        let result = match what {
            What::Tau => d.rnea(&values[0], &values[1], &values[2]),
            What::Gravity => d.gravity(&values[0]),
            What::Coriolis => d.coriolis(&values[0], &values[1]),
            _ => unreachable!("refused above"),
        }
        .map_err(|e| format!("{file}: line {line}: {e}"))?;
        if let Some(col) = time {
            out.number(number(col)?);
        }
        for x in result.iter() {
            out.number(*x);
        }
        out.end_row();
    }
    out.finish()
}
