//! Scenario files (`configs/scenarios/*.toml`): which robot, which plant effects, which
//! controller and trajectory, for how long.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::HilConfig;
use crate::config::{self, ConfigError, LoadOptions, LockedJoint};
use crate::control::Formulation;
use crate::plant::PlantOptions;

/// A parsed, validated scenario (joint-count checks happen when it is built for a model).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Robot description, relative to the scenario file; the built-in IRB 120 when absent.
    #[serde(default)]
    pub robot: Option<PathBuf>,
    /// URDF joints held fixed: `[{ name = "...", position = 0.0 }]` (position: rad or m,
    /// default 0).
    #[serde(default)]
    pub lock_joints: Vec<LockedJoint>,
    /// Gravity in the robot's root frame, m/s² (default: the robot file's; 9.81 down for a
    /// URDF).
    #[serde(default)]
    pub gravity: Option<[f64; 3]>,
    /// The URDF link reported as the tip (default: the child of the last moving joint).
    #[serde(default)]
    pub tip: Option<String>,
    /// Simulated time, s.
    pub duration_s: f64,
    /// Control period, s.
    #[serde(default = "default_period")]
    pub period_s: f64,
    #[serde(default)]
    pub initial: InitialState,
    #[serde(default)]
    pub plant: PlantOptions,
    /// Changes to the plant's robot model.
    #[serde(default)]
    pub plant_model: PlantModelOverrides,
    pub controller: ControllerConfig,
    /// Also run the ideal mathematical model (rigid bodies only) under the same controller,
    /// for the paper's MM-vs-PM comparison.
    #[serde(default)]
    pub compare_with_ideal: bool,
    /// How plant and controller run as separate processes (`armhil run`).
    #[serde(default)]
    pub hil: HilConfig,
}

fn default_period() -> f64 {
    1e-3
}

/// Initial state; zero when absent.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialState {
    pub q: Option<Vec<f64>>,
    pub qd: Option<Vec<f64>>,
}

/// Per-joint overrides of the plant's model.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantModelOverrides {
    /// Reflected rotor inertia per joint, kg m².
    pub armature: Option<Vec<f64>>,
    /// Per-joint factor on the friction torques and viscous coefficient of eq. 21.
    pub friction_scale: Option<Vec<f64>>,
    /// Eq. 21's parameters per joint, replacing the robot file's (a URDF's `<dynamics>`
    /// gives only Coulomb and viscous friction, often zero).
    pub friction: Option<FrictionOverrides>,
    /// Drive torque limit per joint, N m (replacing a URDF's `<limit effort>`).
    pub effort_limit: Option<Vec<f64>>,
    /// Drive speed limit per joint, rad/s (replacing a URDF's `<limit velocity>`).
    pub velocity_limit: Option<Vec<f64>>,
}

/// Eq. 21 per joint (`[plant_model.friction]`); each array has one value per joint.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionOverrides {
    /// Breakaway (static) torque, N m.
    pub breakaway_torque: Vec<f64>,
    /// Coulomb torque, N m.
    pub coulomb_torque: Vec<f64>,
    /// Viscous coefficient, N m s/rad.
    pub viscous_coefficient: Vec<f64>,
    /// Breakaway velocity, rad/s.
    pub breakaway_velocity: Vec<f64>,
}

/// How the controller's model differs from the plant's: per-link factors on mass, centroid
/// and inertia (1 = exact).
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mismatch {
    pub mass: Option<Vec<f64>>,
    pub com: Option<Vec<f64>>,
    pub inertia: Option<Vec<f64>>,
}

/// The reference trajectory (read from a flat table with a `kind` key, so that a type error
/// names its key).
#[derive(Clone, Debug, Deserialize)]
#[serde(try_from = "RawTrajectory")]
pub enum TrajectoryConfig {
    /// The paper's eq. 24.
    PaperEq24,
    /// `q = offset + A sin(2π f t + φ)` per joint.
    Sinusoid {
        amplitude: Vec<f64>,
        frequency_hz: Vec<f64>,
        phase_rad: Option<Vec<f64>>,
        offset: Option<Vec<f64>>,
    },
    /// Quintic rest-to-rest segments through joint-space waypoints (rad) at given times (s).
    Waypoints {
        times_s: Vec<f64>,
        positions: Vec<Vec<f64>>,
    },
}

/// The controller (read from a flat table with a `kind` key).
#[derive(Clone, Debug, Deserialize)]
#[serde(try_from = "RawController")]
pub enum ControllerConfig {
    /// Eq. 22 with `k_p = ω_n²`, `k_d = 2 ω_n`.
    ComputedTorque {
        omega_n: Vec<f64>,
        trajectory: TrajectoryConfig,
        formulation: Formulation,
        delay_samples: u32,
        mismatch: Mismatch,
    },
    /// `τ = K_p e + K_d ė + g(q)`.
    PdGravity {
        kp: Vec<f64>,
        kd: Vec<f64>,
        trajectory: TrajectoryConfig,
        formulation: Formulation,
        delay_samples: u32,
        mismatch: Mismatch,
    },
    /// `τ = [g(q)] + A sin(2π f t)`.
    OpenLoop {
        amplitude: Vec<f64>,
        frequency_hz: f64,
        gravity_compensation: bool,
        /// Evaluate the profile inside the integrator (continuous time, as the reference
        /// simulation does) instead of once per period.
        continuous: bool,
        formulation: Formulation,
        mismatch: Mismatch,
    },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
enum TrajectoryKind {
    PaperEq24,
    Sinusoid,
    Waypoints,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTrajectory {
    kind: TrajectoryKind,
    amplitude: Option<Vec<f64>>,
    frequency_hz: Option<Vec<f64>>,
    phase_rad: Option<Vec<f64>>,
    offset: Option<Vec<f64>>,
    times_s: Option<Vec<f64>>,
    positions: Option<Vec<Vec<f64>>>,
}

/// Which keys a kind takes: `present` lists the keys given; returns an error naming the first
/// key that is missing or does not apply.
fn check_keys(
    table: &str,
    kind: &str,
    present: &[(&str, bool)],
    required: &[&str],
    allowed: &[&str],
) -> Result<(), String> {
    for (key, given) in present {
        if *given && !required.contains(key) && !allowed.contains(key) {
            return Err(format!("{table}.{key} does not apply to kind = \"{kind}\""));
        }
        if !*given && required.contains(key) {
            return Err(format!("{table}.{key} is required for kind = \"{kind}\""));
        }
    }
    Ok(())
}

impl TryFrom<RawTrajectory> for TrajectoryConfig {
    type Error = String;

    fn try_from(r: RawTrajectory) -> Result<Self, String> {
        let present = [
            ("amplitude", r.amplitude.is_some()),
            ("frequency_hz", r.frequency_hz.is_some()),
            ("phase_rad", r.phase_rad.is_some()),
            ("offset", r.offset.is_some()),
            ("times_s", r.times_s.is_some()),
            ("positions", r.positions.is_some()),
        ];
        let t = "controller.trajectory";
        Ok(match r.kind {
            TrajectoryKind::PaperEq24 => {
                check_keys(t, "paper_eq24", &present, &[], &[])?;
                TrajectoryConfig::PaperEq24
            }
            TrajectoryKind::Sinusoid => {
                check_keys(
                    t,
                    "sinusoid",
                    &present,
                    &["amplitude", "frequency_hz"],
                    &["phase_rad", "offset"],
                )?;
                TrajectoryConfig::Sinusoid {
                    amplitude: r.amplitude.unwrap_or_default(),
                    frequency_hz: r.frequency_hz.unwrap_or_default(),
                    phase_rad: r.phase_rad,
                    offset: r.offset,
                }
            }
            TrajectoryKind::Waypoints => {
                check_keys(t, "waypoints", &present, &["times_s", "positions"], &[])?;
                TrajectoryConfig::Waypoints {
                    times_s: r.times_s.unwrap_or_default(),
                    positions: r.positions.unwrap_or_default(),
                }
            }
        })
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
enum ControllerKind {
    ComputedTorque,
    PdGravity,
    OpenLoop,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawController {
    kind: ControllerKind,
    omega_n: Option<Vec<f64>>,
    kp: Option<Vec<f64>>,
    kd: Option<Vec<f64>>,
    trajectory: Option<TrajectoryConfig>,
    formulation: Option<Formulation>,
    delay_samples: Option<u32>,
    mismatch: Option<Mismatch>,
    amplitude: Option<Vec<f64>>,
    frequency_hz: Option<f64>,
    gravity_compensation: Option<bool>,
    continuous: Option<bool>,
}

impl TryFrom<RawController> for ControllerConfig {
    type Error = String;

    fn try_from(r: RawController) -> Result<Self, String> {
        let present = [
            ("omega_n", r.omega_n.is_some()),
            ("kp", r.kp.is_some()),
            ("kd", r.kd.is_some()),
            ("trajectory", r.trajectory.is_some()),
            ("delay_samples", r.delay_samples.is_some()),
            ("amplitude", r.amplitude.is_some()),
            ("frequency_hz", r.frequency_hz.is_some()),
            ("gravity_compensation", r.gravity_compensation.is_some()),
            ("continuous", r.continuous.is_some()),
        ];
        let c = "controller";
        let formulation = r.formulation.unwrap_or_default();
        let mismatch = r.mismatch.unwrap_or_default();
        Ok(match r.kind {
            ControllerKind::ComputedTorque => {
                check_keys(
                    c,
                    "computed_torque",
                    &present,
                    &["omega_n", "trajectory"],
                    &["delay_samples"],
                )?;
                ControllerConfig::ComputedTorque {
                    omega_n: r.omega_n.unwrap_or_default(),
                    trajectory: r.trajectory.unwrap_or(TrajectoryConfig::PaperEq24),
                    formulation,
                    delay_samples: r.delay_samples.unwrap_or(0),
                    mismatch,
                }
            }
            ControllerKind::PdGravity => {
                check_keys(
                    c,
                    "pd_gravity",
                    &present,
                    &["kp", "kd", "trajectory"],
                    &["delay_samples"],
                )?;
                ControllerConfig::PdGravity {
                    kp: r.kp.unwrap_or_default(),
                    kd: r.kd.unwrap_or_default(),
                    trajectory: r.trajectory.unwrap_or(TrajectoryConfig::PaperEq24),
                    formulation,
                    delay_samples: r.delay_samples.unwrap_or(0),
                    mismatch,
                }
            }
            ControllerKind::OpenLoop => {
                check_keys(
                    c,
                    "open_loop",
                    &present,
                    &["amplitude", "frequency_hz"],
                    &["gravity_compensation", "continuous"],
                )?;
                ControllerConfig::OpenLoop {
                    amplitude: r.amplitude.unwrap_or_default(),
                    frequency_hz: r.frequency_hz.unwrap_or_default(),
                    gravity_compensation: r.gravity_compensation.unwrap_or(false),
                    continuous: r.continuous.unwrap_or(false),
                    formulation,
                    mismatch,
                }
            }
        })
    }
}

/// Longest supported command delay, periods.
pub const MAX_DELAY_SAMPLES: u32 = 100;

/// Longest lockstep spin window (`[hil] lockstep_spin_us`), µs.
pub const MAX_LOCKSTEP_SPIN_US: u64 = 1000;

impl Scenario {
    /// Loads and validates a scenario; `robot` is resolved relative to the file.
    pub fn load(path: &Path) -> Result<Scenario, ConfigError> {
        let text = config::read_input_file(path)?;
        let mut scenario = Scenario::parse(&text, path)?;
        if let Some(robot) = &scenario.robot {
            if robot.is_relative() {
                let base = path.parent().unwrap_or(Path::new("."));
                scenario.robot = Some(base.join(robot));
            }
        }
        Ok(scenario)
    }

    /// Parses and validates scenario text (`origin` names it in errors).
    pub fn parse(text: &str, origin: &Path) -> Result<Scenario, ConfigError> {
        let scenario: Scenario = toml::from_str(text).map_err(|e| ConfigError::Parse {
            file: origin.to_path_buf(),
            message: e.to_string(),
        })?;
        scenario.validate().map_err(|e| e.in_file(origin))?;
        Ok(scenario)
    }

    /// How the robot file is read: the scenario's locked joints, gravity and tip.
    pub fn load_options(&self) -> LoadOptions {
        LoadOptions {
            lock_joints: self.lock_joints.clone(),
            gravity: self.gravity,
            tip: self.tip.clone(),
        }
    }

    /// The robot description: the file the scenario names, or the built-in IRB 120 (read
    /// with [`Scenario::load_options`]).
    pub fn load_robot(&self) -> Result<config::RobotDescription, ConfigError> {
        let options = self.load_options();
        match &self.robot {
            Some(path) => config::load_description_with(path, &options),
            None => config::parse_description_with(
                config::IRB120_TOML,
                std::path::Path::new("configs/irb120.toml"),
                &options,
            ),
        }
    }
}
