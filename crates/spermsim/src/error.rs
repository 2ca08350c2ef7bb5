//! Typed errors of the spermsim library.
//!
//! The library never prints and never panics on a user's input: every check of a parameter,
//! mesh or data set returns one of these variants, carrying enough physical context (the field,
//! its value and why it is wrong) for the command-line front end to print a one-line message.

use thiserror::Error;

/// Everything that can go wrong inside the library.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum Error {
    /// A morphological or physical parameter is out of its admissible range.
    #[error("invalid parameter `{field}` = {value}: {why}")]
    InvalidParameter {
        /// Dotted path of the field, as it appears in a TOML file (e.g. `head.length_um`).
        field: String,
        /// The offending value, formatted.
        value: String,
        /// Why it is rejected.
        why: String,
    },
    /// A surface mesh fails a topological or geometric check.
    #[error("invalid mesh `{part}`: {why}")]
    InvalidMesh {
        /// Name of the part (e.g. `head`, `midpiece`).
        part: String,
        /// What is wrong with it.
        why: String,
    },
    /// Measured or imported data are malformed (line numbers are 1-based; 0 = whole data set).
    #[error("invalid data at line {line}: {why}")]
    InvalidData {
        /// 1-based line (or record) number, 0 when the problem is global.
        line: usize,
        /// What is wrong.
        why: String,
    },
    /// A numerical method failed (singular system, no convergence, step collapse).
    #[error("numerical failure in {method}: {why}")]
    Numerical {
        /// Which method failed.
        method: String,
        /// Details, including where/when it failed.
        why: String,
    },
    /// The active flagellum does not beat: a physical outcome of the load (too little motor
    /// moment for its length, head and fluid), not a failure of the stepper. Callers that
    /// tabulate loads turn it into a row without a beat.
    #[error("no sustained oscillation: {0}")]
    NoOscillation(String),
    /// A requested method does not apply to this input.
    #[error("{0}")]
    Unsupported(String),
}

/// Library result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// Shorthand for [`Error::InvalidParameter`].
    pub fn param(
        field: impl Into<String>,
        value: impl std::fmt::Display,
        why: impl Into<String>,
    ) -> Self {
        Error::InvalidParameter {
            field: field.into(),
            value: value.to_string(),
            why: why.into(),
        }
    }
}
