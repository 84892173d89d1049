//! Scenario errors: every one names the file, and where it applies the field and the reason.

use std::path::PathBuf;

/// Why a scenario could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{file}: cannot read the scenario: {source}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The file is not valid TOML, has a field of the wrong type, or has an unknown field.
    #[error("{file}: {message}")]
    Parse {
        /// The file.
        file: PathBuf,
        /// The parser's account, with the line and the field.
        message: String,
    },
    /// A field has a value the simulation cannot use.
    #[error("{file}: field `{field}` = {value}: {reason}")]
    Invalid {
        /// The file.
        file: PathBuf,
        /// TOML path of the field, e.g. `servicers[2].docking_port_m`.
        field: String,
        /// The offending value, as written.
        value: String,
        /// Why it is rejected.
        reason: String,
    },
}
