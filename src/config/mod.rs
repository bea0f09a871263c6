//! Loading and validating robot descriptions (TOML with a D-H table, or URDF), and the range
//! checks every input file shares (scenarios are read by [`crate::scenario`]).
//!
//! Every number is checked at load (by the parser that reads it); an error names the file, the field and the bad value.

mod description;
mod load_options;
mod robot_toml;
mod urdf;
pub(crate) mod validate;

pub use description::RobotDescription;
pub use load_options::{parse_gravity, LoadOptions, LockedJoint, URDF_DEFAULT_GRAVITY};
pub use validate::{joint_array, non_negative_joint_array, positive_joint_array};

use std::path::{Path, PathBuf};

/// Why a robot description could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{file}: cannot read: {source}")]
    Read {
        file: PathBuf,
        source: std::io::Error,
    },
    /// Syntax error, wrong type, missing or unknown key.
    #[error("{file}: {message}")]
    Parse { file: PathBuf, message: String },
    /// A value is out of its valid range.
    #[error("{file}: {field} = {value}: {reason}")]
    Invalid {
        file: PathBuf,
        field: String,
        value: String,
        reason: String,
    },
    /// The description uses something armhil does not model.
    #[error("{file}: not supported: {what}")]
    Unsupported { file: PathBuf, what: String },
    /// The file extension is neither `.toml` nor `.urdf`.
    #[error("{file}: unknown model format: expected a .toml or .urdf file")]
    UnknownFormat { file: PathBuf },
}

/// A field-level problem found by validation, before the file name is attached.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldError {
    pub field: String,
    pub value: String,
    pub reason: String,
}

impl FieldError {
    pub fn new(
        field: impl Into<String>,
        value: impl std::fmt::Debug,
        reason: impl Into<String>,
    ) -> Self {
        FieldError {
            field: field.into(),
            value: format!("{value:?}"),
            reason: reason.into(),
        }
    }

    /// The error under the name of the command-line option that set `field`, when it is
    /// that field's (`--duration` for `duration_s`): the user typed the option, not the key.
    pub fn set_by(mut self, field: &str, option: &str) -> Self {
        if self.field == field {
            self.field = option.into();
        }
        self
    }

    /// Attaches the file name.
    pub fn in_file(self, file: &Path) -> ConfigError {
        ConfigError::Invalid {
            file: file.to_path_buf(),
            field: self.field,
            value: self.value,
            reason: self.reason,
        }
    }
}

/// The largest input file armhil reads (scenario, robot description, states file), bytes.
pub const MAX_INPUT_FILE_BYTES: u64 = 64 << 20;

/// Reads an input file as text: a regular file (not a device, FIFO or folder: `/dev/zero`
/// would be read until memory runs out) of at most [`MAX_INPUT_FILE_BYTES`].
pub fn read_input_file(path: &Path) -> Result<String, ConfigError> {
    let read_error = |source| ConfigError::Read {
        file: path.to_path_buf(),
        source,
    };
    let meta = std::fs::metadata(path).map_err(read_error)?;
    if !meta.is_file() {
        return Err(read_error(std::io::Error::other(
            "not a regular file (a device, FIFO or folder)",
        )));
    }
    if meta.len() > MAX_INPUT_FILE_BYTES {
        return Err(read_error(std::io::Error::other(format!(
            "{} bytes is larger than the {MAX_INPUT_FILE_BYTES} bytes an input file may have",
            meta.len()
        ))));
    }
    std::fs::read_to_string(path).map_err(read_error)
}

/// Loads a robot description from a `.toml` (D-H table) or `.urdf` file and validates it.
pub fn load_description(path: &Path) -> Result<RobotDescription, ConfigError> {
    load_description_with(path, &LoadOptions::default())
}

/// [`load_description`] with locked joints, gravity and tip from `options`.
pub fn load_description_with(
    path: &Path,
    options: &LoadOptions,
) -> Result<RobotDescription, ConfigError> {
    parse_description_with(&read_input_file(path)?, path, options)
}

/// Parses description text; the format follows `path`'s extension (`.toml`, `.urdf` or
/// `.xml`), and `path` names the source in errors.
pub fn parse_description(text: &str, path: &Path) -> Result<RobotDescription, ConfigError> {
    parse_description_with(text, path, &LoadOptions::default())
}

/// [`parse_description`] with `options`. A D-H table has no joints to lock and one tip (D-H
/// frame N): asking for either is an error; gravity replaces the file's.
pub fn parse_description_with(
    text: &str,
    path: &Path,
    options: &LoadOptions,
) -> Result<RobotDescription, ConfigError> {
    match path.extension().and_then(|e| e.to_str()) {
        Some("toml") => {
            let not_for_dh = |what: &str| ConfigError::Unsupported {
                file: path.to_path_buf(),
                what: format!("{what} on a D-H table (it applies to URDF models)"),
            };
            if !options.lock_joints.is_empty() {
                return Err(not_for_dh("lock_joints"));
            }
            if options.tip.is_some() {
                return Err(not_for_dh("a tip link"));
            }
            let mut description = robot_toml::parse(text, path)?;
            if let Some(g) = options.gravity {
                validate::gravity("gravity", &g).map_err(|e| e.in_file(path))?;
                description.gravity = g.into();
            }
            Ok(description)
        }
        Some("urdf") | Some("xml") => urdf::parse(text, path, options),
        _ => Err(ConfigError::UnknownFormat {
            file: path.to_path_buf(),
        }),
    }
}

/// Loads a description and fixes its joint count to `N`.
pub fn load_model<const N: usize>(path: &Path) -> Result<crate::model::RobotModel<N>, ConfigError> {
    load_description(path)?
        .into_model::<N>()
        .map_err(|e| e.in_file(path))
}

/// The path of the paper's IRB 120 config shipped in `configs/`.
pub fn irb120_config_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/irb120.toml")
}

/// The text of configs/irb120.toml, built into the binary.
pub const IRB120_TOML: &str = include_str!("../../configs/irb120.toml");

/// The built-in IRB 120 (configs/irb120.toml as compiled in).
pub fn irb120_description() -> RobotDescription {
    parse_description(IRB120_TOML, Path::new("configs/irb120.toml"))
        .expect("the built-in configs/irb120.toml is valid (checked by the tests)")
}
