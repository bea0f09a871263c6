//! Scenario files (`configs/scenarios/*.toml`): which robot, which plant effects, which
//! controller and trajectory, for how long.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::{validate, ConfigError, FieldError};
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

/// Realtime: the plant owns a 1 kHz clock and a deadline. Lockstep: the plant waits for every
/// torque, as fast as the pair can go (bit-identical to `armhil sim`).
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Deserialize, serde::Serialize, Default, clap::ValueEnum,
)]
#[serde(rename_all = "snake_case")]
pub enum HilMode {
    #[default]
    Realtime,
    Lockstep,
}

/// What the plant applies when the torque misses its deadline.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, serde::Serialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum MissPolicy {
    #[default]
    HoldLast,
    Zero,
}

/// HIL settings (`[hil]`); every field has a default.
#[derive(Clone, Debug, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct HilConfig {
    pub mode: HilMode,
    /// Torque deadline after the state is published, µs.
    pub deadline_us: u64,
    pub on_miss: MissPolicy,
    /// Consecutive misses that fault the plant (it brakes and holds position).
    pub max_consecutive_misses: u32,
    /// Resume stepping when a controller answers again after a fault.
    pub resume_after_fault: bool,
    /// The run fails (non-zero exit) below this share of ticks answered in time, %.
    pub required_compliance_percent: f64,
    /// Spin on the subscriber instead of blocking on events (dedicated cores only).
    pub busy_poll: bool,
    /// Sleep until this long before each tick, then spin; 0 = plain clock_nanosleep, µs.
    pub spin_us: u64,
    /// Tick phase relative to the millisecond grid, µs (off the kernel's 250 Hz tick).
    pub phase_offset_us: u64,
    /// CPU for the plant and for the controller (none: no pinning).
    pub plant_cpu: Option<usize>,
    pub controller_cpu: Option<usize>,
    /// SCHED_FIFO priorities (none: SCHED_OTHER).
    pub plant_priority: Option<i32>,
    pub controller_priority: Option<i32>,
    pub lock_memory: bool,
    /// Hold /dev/cpu_dma_latency at 0 during the run.
    pub cpu_dma_latency: bool,
    /// The controller gives up when no state arrives for this long, ms.
    pub plant_timeout_ms: u64,
    /// Both sides wait this long for their peer at start, ms.
    pub startup_timeout_ms: u64,
    /// One status line per this many seconds of run time (0: none).
    pub status_interval_s: f64,
}

impl HilConfig {
    /// The same without real-time settings: no pinning, no SCHED_FIFO, no mlockall, no
    /// PM-QoS (`--no-rt`; for a process that applies its own, or shares the cores).
    pub fn without_rt(self) -> Self {
        HilConfig {
            plant_cpu: None,
            controller_cpu: None,
            plant_priority: None,
            controller_priority: None,
            lock_memory: false,
            cpu_dma_latency: false,
            ..self
        }
    }
}

impl Default for HilConfig {
    fn default() -> Self {
        HilConfig {
            mode: HilMode::Realtime,
            deadline_us: 500,
            on_miss: MissPolicy::HoldLast,
            max_consecutive_misses: 20,
            resume_after_fault: true,
            required_compliance_percent: 99.0,
            busy_poll: false,
            spin_us: 50,
            phase_offset_us: 500,
            plant_cpu: Some(0),
            controller_cpu: Some(1),
            plant_priority: Some(80),
            controller_priority: Some(70),
            lock_memory: true,
            cpu_dma_latency: true,
            plant_timeout_ms: 1000,
            startup_timeout_ms: 10_000,
            status_interval_s: 1.0,
        }
    }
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

impl Scenario {
    /// Loads and validates a scenario; `robot` is resolved relative to the file.
    pub fn load(path: &Path) -> Result<Scenario, ConfigError> {
        let text = super::read_input_file(path)?;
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

    /// The robot description: the file the scenario names, or the built-in IRB 120.
    pub fn load_robot(&self) -> Result<super::RobotDescription, ConfigError> {
        match &self.robot {
            Some(path) => super::load_description(path),
            None => Ok(super::irb120_description()),
        }
    }

    /// Every range check of the scenario (run again after command-line overrides).
    pub fn validate(&self) -> Result<(), FieldError> {
        use validate::physical::{MAX_PERIODS, MAX_PERIOD_S, MIN_PERIOD_S};
        validate::file_name("name", &self.name)?;
        validate::positive("duration_s", self.duration_s)?;
        validate::within("period_s", self.period_s, MIN_PERIOD_S, MAX_PERIOD_S, "s")?;
        validate::within(
            "duration_s",
            self.duration_s,
            0.0,
            MAX_PERIODS * self.period_s,
            "s (a billion periods)",
        )?;
        let p = &self.plant;
        if p.substeps == 0 || p.substeps > 10_000 {
            return Err(FieldError::new(
                "plant.substeps",
                p.substeps,
                "must be 1 to 10000",
            ));
        }
        validate::positive("plant.max_command_torque", p.max_command_torque)?;
        if let Some(stops) = &p.end_stops {
            validate::positive("plant.end_stops.natural_frequency", stops.natural_frequency)?;
            validate::non_negative("plant.end_stops.damping_ratio", stops.damping_ratio)?;
        }
        validate::non_negative(
            "plant.sensor.position_noise_std",
            p.sensor.position_noise_std,
        )?;
        validate::non_negative(
            "plant.sensor.velocity_noise_std",
            p.sensor.velocity_noise_std,
        )?;
        let delay = match &self.controller {
            ControllerConfig::ComputedTorque { delay_samples, .. }
            | ControllerConfig::PdGravity { delay_samples, .. } => *delay_samples,
            ControllerConfig::OpenLoop { frequency_hz, .. } => {
                validate::finite("controller.frequency_hz", *frequency_hz)?;
                0
            }
        };
        let h = &self.hil;
        if h.deadline_us == 0 || h.deadline_us as f64 > self.period_s * 1e6 {
            return Err(FieldError::new(
                "hil.deadline_us",
                h.deadline_us,
                "must be within the control period",
            ));
        }
        if !(0.0..=100.0).contains(&h.required_compliance_percent) {
            return Err(FieldError::new(
                "hil.required_compliance_percent",
                h.required_compliance_percent,
                "must be 0 to 100",
            ));
        }
        for (field, p) in [
            ("hil.plant_priority", h.plant_priority),
            ("hil.controller_priority", h.controller_priority),
        ] {
            if let Some(p) = p {
                if !(1..=99).contains(&p) {
                    return Err(FieldError::new(
                        field,
                        p,
                        "SCHED_FIFO priorities are 1 to 99",
                    ));
                }
            }
        }
        validate::non_negative("hil.status_interval_s", h.status_interval_s)?;
        if delay > MAX_DELAY_SAMPLES {
            return Err(FieldError::new(
                "controller.delay_samples",
                delay,
                format!("must be at most {MAX_DELAY_SAMPLES}"),
            ));
        }
        Ok(())
    }
}

/// Checks a per-joint array: `dof` finite numbers.
pub fn joint_array(field: &str, values: &[f64], dof: usize) -> Result<Vec<f64>, FieldError> {
    if values.len() != dof {
        return Err(FieldError::new(
            field,
            values,
            format!("expected an array of {dof} numbers (one per joint)"),
        ));
    }
    validate::all_finite(field, values)?;
    Ok(values.to_vec())
}

/// Checks a per-joint array of positive numbers.
pub fn positive_joint_array(
    field: &str,
    values: &[f64],
    dof: usize,
) -> Result<Vec<f64>, FieldError> {
    let v = joint_array(field, values, dof)?;
    for (i, x) in v.iter().enumerate() {
        validate::positive(&format!("{field}[{i}]"), *x)?;
    }
    Ok(v)
}

/// Checks a per-joint array of non-negative numbers.
pub fn non_negative_joint_array(
    field: &str,
    values: &[f64],
    dof: usize,
) -> Result<Vec<f64>, FieldError> {
    let v = joint_array(field, values, dof)?;
    for (i, x) in v.iter().enumerate() {
        validate::non_negative(&format!("{field}[{i}]"), *x)?;
    }
    Ok(v)
}
