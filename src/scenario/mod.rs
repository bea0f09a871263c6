//! Scenarios (`configs/scenarios/*.toml`): which robot, which plant effects, which controller
//! and trajectory, for how long, and how the HIL processes run. `schema` reads and
//! `validate` checks a file; `build` turns it into the plant, the controller and the loop
//! settings for an `N`-joint model.

mod build;
mod hil_settings;
mod schema;
mod validate;

use std::path::{Path, PathBuf};

use crate::config::ConfigError;

pub use build::{build, build_for, load, LoopSettings, PlantSide, SimSetup};
pub use hil_settings::{HilConfig, HilMode, MissPolicy};
pub use schema::{
    ControllerConfig, FrictionOverrides, InitialState, Mismatch, PlantModelOverrides, Scenario,
    TrajectoryConfig, MAX_DELAY_SAMPLES, MAX_LOCKSTEP_SPIN_US,
};

/// The default scenario (configs/scenarios/ctc_friction.toml, the paper's Fig. 10), built in.
pub const DEFAULT_SCENARIO_TOML: &str = include_str!("../../configs/scenarios/ctc_friction.toml");
/// How the built-in default scenario is named in messages.
pub const DEFAULT_SCENARIO_NAME: &str = "configs/scenarios/ctc_friction.toml (built in)";

/// Loads a scenario file, or the built-in default when `path` is `None`; returns it with
/// the name to use in messages.
pub fn load_scenario(path: Option<&Path>) -> Result<(Scenario, PathBuf), ConfigError> {
    match path {
        Some(p) => Scenario::load(p).map(|s| (s, p.to_path_buf())),
        None => Scenario::parse(DEFAULT_SCENARIO_TOML, Path::new(DEFAULT_SCENARIO_NAME))
            .map(|s| (s, PathBuf::from(DEFAULT_SCENARIO_NAME))),
    }
}
