//! The figures of `poekin path`, drawn with plotters through `render`: the path figure (three
//! orthographic views of the arm and the paths plus a detail of the paths, in mm, with a
//! legend; `views`, `legend`) and the joints figure (every joint value and the position and
//! orientation error per path point; `joints`). Both render to SVG or PNG.

mod arms;
mod joints;
mod legend;
mod views;

use nalgebra::Vector3;
use plotters::style::RGBColor;

use poekin_model::spec::JointKind;

pub(crate) use super::render::Format;
use super::render::{self, panel};

/// Colours: target, achieved, not converged, RCM, and one per drawn arm.
const TARGET: RGBColor = RGBColor(31, 119, 180);
const ACHIEVED: RGBColor = RGBColor(255, 127, 14);
const FAILED: RGBColor = RGBColor(214, 0, 0);
const RCM_COLOUR: RGBColor = RGBColor(148, 0, 160);
const ARM_COLOURS: [RGBColor; 6] = [
    RGBColor(60, 60, 60),
    RGBColor(44, 160, 44),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
    RGBColor(188, 189, 34),
    RGBColor(127, 127, 127),
];

/// Which figure to draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Figure {
    /// Orthographic views of arm and paths.
    Path,
    /// Joint values and errors per path point.
    Joints,
}

/// One joint's trace for the joints figure.
pub(crate) struct JointTrace {
    pub name: String,
    pub kind: JointKind,
    /// Limits (rad or m).
    pub lower: f64,
    pub upper: f64,
    /// Value at every path point (rad or m).
    pub values: Vec<f64>,
}

/// Everything the figures show; positions in the base frame (m), converted to mm when drawn.
pub(crate) struct PathPlot {
    pub robot: String,
    pub frame: String,
    /// The IK method as a reader should see it, e.g. "closed form".
    pub method: String,
    /// Where the targets came from, e.g. "arc, radius 30 mm, sweep 180°".
    pub source: String,
    pub target: Vec<Vector3<f64>>,
    pub achieved: Vec<Vector3<f64>>,
    pub converged: Vec<bool>,
    /// Arm drawings: path point index and the frame origins from the base out (m).
    pub arms: Vec<(usize, Vec<Vector3<f64>>)>,
    /// The remote centre of motion (m), or why there is none to draw.
    pub rcm: Result<Vector3<f64>, String>,
    pub joints: Vec<JointTrace>,
    /// Per path point (m, rad).
    pub position_error: Vec<f64>,
    pub orientation_error: Vec<f64>,
}

impl PathPlot {
    fn failed(&self) -> usize {
        self.converged.iter().filter(|c| !**c).count()
    }

    /// "K of N not converged", the count every figure and test reads.
    pub(crate) fn failed_text(&self) -> String {
        format!(
            "{} of {} not converged",
            self.failed(),
            self.converged.len()
        )
    }

    fn header(&self) -> String {
        format!(
            "{}, frame {}: IK method {}",
            self.robot, self.frame, self.method
        )
    }
}

/// Renders `figure` of `data` as `format` into `file`.
pub(crate) fn write(
    figure: Figure,
    data: &PathPlot,
    format: Format,
    file: &str,
) -> Result<(), String> {
    match figure {
        Figure::Path => render::write(file, format, (1400, 1250), |root| views::draw(data, root)),
        Figure::Joints => render::write(file, format, panel::size(data.joints.len() + 2), |root| {
            joints::draw(data, root)
        }),
    }
}

/// A number in short scientific form, "1.2e-15".
fn sci(v: f64) -> String {
    format!("{v:.1e}")
}
