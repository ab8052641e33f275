//! Errors of the evaluation stage (bad joint vectors, unknown frames).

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
}
