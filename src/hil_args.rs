//! Command-line options shared by armhil-plant, armhil-controller and `armhil run`: one
//! definition, one set of overrides, one validation after them.

use std::ffi::OsString;
use std::path::PathBuf;

use clap::{Args, ValueEnum};

use crate::config::{self, ConfigError, HilMode, RobotDescription, Scenario};

#[derive(Args, Clone, Debug)]
pub struct HilArgs {
    /// Scenario file (configs/scenarios/*.toml); the built-in ctc_friction scenario when absent.
    pub scenario: Option<PathBuf>,
    /// Service prefix: plant and controller meet under armhil/<prefix>/ (machine-wide).
    /// Default: "default"; for `armhil run` a private one of its own (run-<pid>).
    #[arg(long)]
    pub prefix: Option<String>,
    /// The token that pairs a plant with its controller: the plant counts only torques that
    /// carry it (`armhil run` passes a fresh one to both of its children; 0: none).
    #[arg(long, default_value_t = 0)]
    pub run_token: u32,
    /// iceoryx2 domain (file-name prefix of its shared memory); peers must use the same one.
    #[arg(long, env = "ARMHIL_DOMAIN", default_value = crate::transport::DEFAULT_DOMAIN)]
    pub domain: String,
    /// Override the scenario's [hil] mode.
    #[arg(long, value_enum)]
    pub mode: Option<HilMode>,
    /// Override the scenario's duration, s.
    #[arg(long)]
    pub duration: Option<f64>,
    /// Override the torque deadline after each state, µs.
    #[arg(long)]
    pub deadline_us: Option<u64>,
    /// Override the required deadline compliance, %.
    #[arg(long)]
    pub require: Option<f64>,
    /// Spin instead of blocking on events (dedicated cores only).
    #[arg(long)]
    pub busy_poll: bool,
    /// Apply no real-time settings (no pinning, SCHED_FIFO, mlockall or PM-QoS).
    #[arg(long)]
    pub no_rt: bool,
    /// Override the plant's CPU.
    #[arg(long)]
    pub plant_cpu: Option<usize>,
    /// Override the controller's CPU.
    #[arg(long)]
    pub controller_cpu: Option<usize>,
}

impl HilArgs {
    /// Loads the scenario, applies the overrides and loads its robot.
    pub fn load(&self) -> Result<(Scenario, RobotDescription, PathBuf), ConfigError> {
        let (mut scenario, origin) = config::load_scenario(self.scenario.as_deref())?;
        let h = &mut scenario.hil;
        if let Some(mode) = self.mode {
            h.mode = mode;
        }
        if let Some(d) = self.deadline_us {
            h.deadline_us = d;
        }
        if let Some(r) = self.require {
            h.required_compliance_percent = r;
        }
        if self.busy_poll {
            h.busy_poll = true;
        }
        if self.no_rt {
            *h = h.clone().without_rt();
        }
        if self.plant_cpu.is_some() {
            h.plant_cpu = self.plant_cpu;
        }
        if self.controller_cpu.is_some() {
            h.controller_cpu = self.controller_cpu;
        }
        if let Some(d) = self.duration {
            scenario.duration_s = d;
        }
        // Re-check what the overrides may have broken.
        let text_check = (scenario.duration_s > 0.0 && scenario.duration_s.is_finite())
            .then_some(())
            .ok_or_else(|| {
                config::FieldError::new("--duration", scenario.duration_s, "must be positive")
                    .in_file(&origin)
            });
        text_check?;
        if scenario.hil.deadline_us == 0
            || scenario.hil.deadline_us as f64 > scenario.period_s * 1e6
        {
            return Err(config::FieldError::new(
                "--deadline-us",
                scenario.hil.deadline_us,
                "must be within the control period",
            )
            .in_file(&origin));
        }
        if !(0.0..=100.0).contains(&scenario.hil.required_compliance_percent) {
            return Err(config::FieldError::new(
                "--require",
                scenario.hil.required_compliance_percent,
                "must be 0 to 100",
            )
            .in_file(&origin));
        }
        crate::wire::validate_prefix(self.prefix()).map_err(|reason| {
            config::FieldError {
                field: "--prefix".into(),
                value: format!("{:?}", self.prefix()),
                reason,
            }
            .in_file(&origin)
        })?;
        crate::transport::domain_config(&self.domain).map_err(|reason| {
            config::FieldError {
                field: "--domain".into(),
                value: format!("{:?}", self.domain),
                reason,
            }
            .in_file(&origin)
        })?;
        // The same checks as the file's, on the overridden values.
        scenario.validate().map_err(|e| e.in_file(&origin))?;
        let robot = scenario.load_robot()?;
        if robot.dof() != crate::wire::JOINTS {
            return Err(ConfigError::Unsupported {
                file: origin.clone(),
                what: format!(
                    "{} joints over the wire (ABI v{} carries {})",
                    robot.dof(),
                    crate::wire::ABI_VERSION,
                    crate::wire::JOINTS
                ),
            });
        }
        Ok((scenario, robot, origin))
    }

    /// Loads the scenario and builds the plant and controller of a HIL binary; on bad input
    /// prints `tool: error: ...` and gives the exit code to return.
    pub fn load_setup(
        &self,
        tool: &str,
    ) -> Result<(Scenario, crate::sim::SimSetup<6>), std::process::ExitCode> {
        let bad = |e: &dyn std::fmt::Display| {
            crate::note!("{tool}: error: {e}");
            std::process::ExitCode::from(exit::BAD_INPUT)
        };
        let (scenario, robot, origin) = self.load().map_err(|e| bad(&e))?;
        let setup = crate::sim::build_for::<6>(&scenario, robot, &origin).map_err(|e| bad(&e))?;
        Ok((scenario, setup))
    }

    /// The prefix: `--prefix`, or "default".
    pub fn prefix(&self) -> &str {
        self.prefix.as_deref().unwrap_or("default")
    }

    /// The same options as arguments for a child process.
    pub fn to_args(&self) -> Vec<OsString> {
        let mut args: Vec<OsString> = Vec::new();
        if let Some(s) = &self.scenario {
            args.push(s.into());
        }
        args.extend(["--prefix".into(), self.prefix().into()]);
        args.extend(["--run-token".into(), self.run_token.to_string().into()]);
        args.extend(["--domain".into(), self.domain.clone().into()]);
        if let Some(m) = self.mode {
            let name = m.to_possible_value().expect("every mode has a name");
            args.extend(["--mode".into(), name.get_name().into()]);
        }
        let mut push = |flag: &str, value: Option<String>| {
            if let Some(v) = value {
                args.extend([flag.into(), v.into()]);
            }
        };
        push("--duration", self.duration.map(|d| d.to_string()));
        push("--deadline-us", self.deadline_us.map(|d| d.to_string()));
        push("--require", self.require.map(|d| d.to_string()));
        push("--plant-cpu", self.plant_cpu.map(|d| d.to_string()));
        push(
            "--controller-cpu",
            self.controller_cpu.map(|d| d.to_string()),
        );
        if self.busy_poll {
            args.push("--busy-poll".into());
        }
        if self.no_rt {
            args.push("--no-rt".into());
        }
        args
    }
}

/// Where runs of `scenario` go without `--out`: `out/<scenario>-hil/<run id>/`.
pub fn default_out_parent(scenario: &Scenario) -> PathBuf {
    PathBuf::from("out").join(format!("{}-hil", scenario.name))
}

/// The exit codes (one table for every binary: `crate::exit_code`).
pub use crate::exit_code as exit;
