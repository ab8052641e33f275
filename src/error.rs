//! Errors of the evaluation stage (bad joint vectors, unknown frames, unavailable engines).

/// Why an evaluation was refused. Evaluators never panic on bad input: they return this.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EvalError {
    /// q has the wrong number of entries.
    #[error(
        "wrong number of joint values: robot {robot} has {expected} joints ({names}), got {found}"
    )]
    WrongLength {
        /// Robot name.
        robot: String,
        /// Number of joints.
        expected: usize,
        /// Length of the given q.
        found: usize,
        /// Joint names in order.
        names: String,
    },
    /// An entry of q is NaN or infinite.
    #[error("joint value q[{index}] ({joint}) is not finite: {value}")]
    NotFinite {
        /// Index into q.
        index: usize,
        /// Joint name.
        joint: String,
        /// The value.
        value: f64,
    },
    /// No frame of this name.
    #[error("unknown frame {name:?}; frames of {robot}: {known}")]
    UnknownFrame {
        /// Robot name.
        robot: String,
        /// Requested name.
        name: String,
        /// Frame names.
        known: String,
    },
    /// A batch's output slices do not match its configurations.
    #[error("batch of {configurations} configurations given {outputs} output slots")]
    BatchLength {
        /// Number of configurations.
        configurations: usize,
        /// Length of an output slice.
        outputs: usize,
    },
    /// A joint value of one configuration of a batch is NaN or infinite.
    #[error("batch configuration {configuration}: joint value q[{index}] is not finite: {value}")]
    BatchNotFinite {
        /// Index of the configuration in the batch.
        configuration: usize,
        /// Index into q.
        index: usize,
        /// The value.
        value: f64,
    },
    /// The spec has no DH table, or no DH row for this frame.
    #[error("{0}")]
    NoDh(String),
    /// `Engine::Generated`: poekin has no code compiled in for a robot of this name.
    #[error("no compiled-in code for robot {robot:?} (compiled in: {compiled})")]
    NotCompiled {
        /// Robot name.
        robot: String,
        /// The robots compiled in.
        compiled: String,
    },
    /// `Engine::Generated`: the code compiled in for this robot name was generated from other
    /// spec text.
    #[error(
        "{file} (sha256 {sha256}) is not the spec the compiled-in code for {robot:?} was generated from (sha256 {compiled}); rebuild poekin with this spec"
    )]
    OtherSpec {
        /// The spec file the robot was loaded from.
        file: String,
        /// SHA-256 of its text.
        sha256: String,
        /// Robot name.
        robot: String,
        /// SHA-256 of the spec text the compiled-in code was generated from.
        compiled: String,
    },
    /// `Engine::Generated`: the robot was built from a model, so its spec text (and whether
    /// compiled-in code matches it) is unknown.
    #[error(
        "robot {robot:?} was built from a model, not loaded from spec text, so no compiled-in code can be matched to it; load it with Robot::from_file or Robot::from_source"
    )]
    NoSpecText {
        /// Robot name.
        robot: String,
    },
    /// `Engine::Generated`: the code of this frame is not compiled in.
    #[error(
        "frame {frame:?} of robot {robot:?} is not compiled in (compiled-in frames: {compiled})"
    )]
    FrameNotCompiled {
        /// Robot name.
        robot: String,
        /// Frame name.
        frame: String,
        /// The frames compiled in.
        compiled: String,
    },
    /// A bug in poekin (an engine refused a query its checks had passed); please report it.
    #[error("internal error: {0}")]
    Internal(&'static str),
}
