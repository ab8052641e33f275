//! Reading measured joint data from CSV files.
//!
//! # Column map
//!
//! A [`ColumnMap`] says where each signal is: for `n` joints, the columns (0-based) of the
//! positions, optionally the velocities and a time stamp, and the torques, and how many
//! columns every line has. [`ColumnMap::dvrk`] is the format the dVRK logging scripts write
//! (no header, no time column, 21 columns: `q1..q7`, `qdot1..qdot7`, `tau1..tau7` in rad, m,
//! rad/s, m/s, N m, N, at a fixed 200 Hz). For another robot, build the map by hand, e.g.
//! `t, q1..q6, tau1..tau6` with a header line:
//!
//! ```
//! use poekin::identify::ColumnMap;
//! let map = ColumnMap {
//!     columns: 13,
//!     header: true,
//!     time: Some(0),
//!     q: (1..7).collect(),
//!     qd: None,
//!     tau: (7..13).collect(),
//!     measured_space: false,
//! };
//! assert!(map.check(6).is_ok());
//! ```
//!
//! Every field must be a finite number; blank lines are skipped. A time column must increase
//! uniformly (each step within 1 % of the mean step); its mean step gives the sample rate.

use std::path::Path;

use super::IdentifyError;

/// Where the signals are in each line of a CSV file (all indices 0-based).
#[derive(Debug, Clone, PartialEq)]
pub struct ColumnMap {
    /// Number of fields every line must have.
    pub columns: usize,
    /// Whether the first line is a header (skipped).
    pub header: bool,
    /// Column of the time stamp (s), if any.
    pub time: Option<usize>,
    /// Columns of the joint positions, one per joint in the spec's joint order (rad, m).
    pub q: Vec<usize>,
    /// Columns of the measured joint velocities (rad/s, m/s), if any; without them velocities
    /// are differentiated from the positions.
    pub qd: Option<Vec<usize>>,
    /// Columns of the measured joint torques (N m, N).
    pub tau: Vec<usize>,
    /// Whether the columns are in the robot's measured joint space (`[dynamics.coupling]` of
    /// the spec, e.g. the dVRK's wrist joints) and must be mapped to the model's coordinates.
    pub measured_space: bool,
}

impl ColumnMap {
    /// The dVRK logging format for `n` joints (7 for the PSM): `q`, `qdot`, `tau`, `3 n`
    /// columns, no header, no time, in the dVRK's joint space.
    pub fn dvrk(n: usize) -> ColumnMap {
        ColumnMap {
            columns: 3 * n,
            header: false,
            time: None,
            q: (0..n).collect(),
            qd: Some((n..2 * n).collect()),
            tau: (2 * n..3 * n).collect(),
            measured_space: true,
        }
    }

    /// Checks the map against a robot with `dof` joints: one column per joint for each
    /// signal, all within `columns`.
    pub fn check(&self, dof: usize) -> Result<(), IdentifyError> {
        let bad = |what: &str, v: &[usize]| -> Option<String> {
            if v.len() != dof {
                return Some(format!(
                    "column map: {} {what} columns for a robot with {dof} joints",
                    v.len()
                ));
            }
            v.iter().find(|&&c| c >= self.columns).map(|c| {
                format!(
                    "column map: {what} column {c} is not below {}",
                    self.columns
                )
            })
        };
        let mut problems = vec![bad("q", &self.q), bad("tau", &self.tau)];
        if let Some(qd) = &self.qd {
            problems.push(bad("qd", qd));
        }
        if let Some(t) = self.time
            && t >= self.columns
        {
            problems.push(Some(format!(
                "column map: time column {t} is not below {}",
                self.columns
            )));
        }
        match problems.into_iter().flatten().next() {
            Some(p) => Err(IdentifyError::Options(p)),
            None => Ok(()),
        }
    }
}

/// Signals read from a file, per joint (`q[j][k]`: joint `j`, sample `k`), as in the file
/// (measured joint space when [`ColumnMap::measured_space`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// The file (for messages).
    pub source: String,
    /// Sample rate (Hz): from the time column, else as given.
    pub rate: f64,
    /// Positions per joint (rad, m).
    pub q: Vec<Vec<f64>>,
    /// Measured velocities per joint (rad/s, m/s), if the map has them.
    pub qd: Option<Vec<Vec<f64>>>,
    /// Torques per joint (N m, N).
    pub tau: Vec<Vec<f64>>,
}

impl Recording {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.q.first().map_or(0, Vec::len)
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Reads `path` with `map`; `rate` (Hz) is the sample rate when the map has no time column.
/// Errors name the file, line and column (1-based) and the problem.
pub fn read_csv(path: &Path, map: &ColumnMap, rate: f64) -> Result<Recording, IdentifyError> {
    let text = std::fs::read(path).map_err(|e| IdentifyError::Io {
        file: path.display().to_string(),
        problem: e.to_string(),
    })?;
    parse_csv(&path.display().to_string(), &text, map, rate)
}

/// [`read_csv`] on text already in memory; `source` names it in errors.
pub fn parse_csv(
    source: &str,
    text: &[u8],
    map: &ColumnMap,
    rate: f64,
) -> Result<Recording, IdentifyError> {
    let err = |line: u64, column: Option<usize>, problem: String| IdentifyError::Csv {
        file: source.to_string(),
        line,
        column,
        problem,
    };
    let n = map.q.len();
    let mut rec = Recording {
        source: source.to_string(),
        rate,
        q: vec![Vec::new(); n],
        qd: map.qd.as_ref().map(|_| vec![Vec::new(); n]),
        tau: vec![Vec::new(); n],
    };
    let mut times = Vec::new();
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(map.header)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text);
    let mut values = vec![0.0; map.columns];
    let mut last_line = 0;
    for record in reader.records() {
        let record = record.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            err(
                line,
                None,
                format!("not readable as CSV: {}", e.kind_text()),
            )
        })?;
        let line = record.position().map_or(0, |p| p.line());
        last_line = line;
        if record.len() == 1 && record[0].is_empty() {
            continue;
        }
        if record.len() != map.columns {
            return Err(err(
                line,
                None,
                format!(
                    "{} fields, expected {} ({})",
                    record.len(),
                    map.columns,
                    if map.time.is_none() && map.columns == 3 * n {
                        format!("q, qdot, tau of {n} joints")
                    } else {
                        "the column map".to_string()
                    }
                ),
            ));
        }
        for (c, field) in record.iter().enumerate() {
            let v: f64 = field.parse().map_err(|_| {
                err(
                    line,
                    Some(c + 1),
                    format!("{:?} is not a number", truncate(field)),
                )
            })?;
            if !v.is_finite() {
                return Err(err(line, Some(c + 1), format!("{field} is not finite")));
            }
            values[c] = v;
        }
        for j in 0..n {
            rec.q[j].push(values[map.q[j]]);
            rec.tau[j].push(values[map.tau[j]]);
            if let (Some(cols), Some(qd)) = (&map.qd, &mut rec.qd) {
                qd[j].push(values[cols[j]]);
            }
        }
        if let Some(t) = map.time {
            times.push((line, values[t]));
        }
    }
    if rec.is_empty() {
        return Err(err(last_line.max(1), None, "no data lines".to_string()));
    }
    if map.time.is_some() {
        rec.rate = rate_from_times(&times).map_err(|(line, p)| err(line, None, p))?;
    }
    Ok(rec)
}

/// The sample rate of uniformly increasing time stamps, or the line and problem.
fn rate_from_times(times: &[(u64, f64)]) -> Result<f64, (u64, String)> {
    if times.len() < 2 {
        return Err((
            times[0].0,
            "one time stamp gives no sample rate".to_string(),
        ));
    }
    let span = times[times.len() - 1].1 - times[0].1;
    let step = span / (times.len() - 1) as f64;
    if step.is_nan() || step <= 0.0 {
        return Err((times[0].0, "time does not increase".to_string()));
    }
    for w in times.windows(2) {
        let dt = w[1].1 - w[0].1;
        if (dt - step).abs() > 0.01 * step {
            return Err((
                w[1].0,
                format!(
                    "non-uniform time: step {dt} s from the line before, the mean step is {step} s"
                ),
            ));
        }
    }
    Ok(1.0 / step)
}

/// A field shortened for a message.
fn truncate(s: &str) -> String {
    if s.chars().count() > 40 {
        format!("{}...", s.chars().take(40).collect::<String>())
    } else {
        s.to_string()
    }
}

trait KindText {
    fn kind_text(&self) -> String;
}

impl KindText for csv::Error {
    fn kind_text(&self) -> String {
        match self.kind() {
            csv::ErrorKind::Utf8 { err, .. } => format!("invalid UTF-8 ({err})"),
            _ => self.to_string(),
        }
    }
}
