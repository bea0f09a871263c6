//! Command-line options shared by armhil-plant, armhil-controller and `armhil run`: one
//! definition, one set of overrides, one validation after them.

use std::ffi::OsString;
use std::path::PathBuf;

use clap::{Args, ValueEnum};

use crate::config::{self, ConfigError, RobotDescription};
use crate::scenario::{self, HilMode, Scenario};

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
    #[arg(long, allow_negative_numbers = true)]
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
    /// Override [hil] lockstep_spin_us: in lockstep, how long each side polls for its answer
    /// before it sleeps on the event, spinning on two cores, yielding the core on one, µs (0:
    /// it sleeps at once).
    #[arg(long, value_name = "US")]
    pub lockstep_spin_us: Option<u64>,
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

/// `--live [ADDR]`: the Foxglove WebSocket view of a plant (docs/visualize.md).
#[derive(clap::Args, Clone, Debug)]
pub struct LiveArgs {
    /// Stream the run to Foxglove over WebSocket while it goes (default address
    /// 127.0.0.1:8765; port 0: any free port, printed at start).
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = crate::view::DEFAULT_LIVE_ADDR)]
    pub live: Option<std::net::SocketAddr>,
    /// Joint states, reference and timing sent live per second (events are never decimated).
    #[arg(long, default_value_t = 100.0, value_parser = positive_rate)]
    pub live_state_hz: f64,
    /// Link transforms sent live per second.
    #[arg(long, default_value_t = 30.0, value_parser = positive_rate)]
    pub live_tf_hz: f64,
}

fn positive_rate(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= 1e6 => Ok(v),
        _ => Err(format!("{text:?} is not a rate in Hz (0 < rate <= 1e6)")),
    }
}

impl LiveArgs {
    pub fn options(&self) -> Option<crate::view::LiveOptions> {
        self.live.map(|addr| crate::view::LiveOptions {
            state_hz: self.live_state_hz,
            tf_hz: self.live_tf_hz,
            ..crate::view::LiveOptions::new(addr)
        })
    }

    /// The same options for a child `armhil-plant`.
    pub fn child_args(&self) -> Vec<String> {
        match self.live {
            Some(addr) => vec![
                format!("--live={addr}"),
                format!("--live-state-hz={}", self.live_state_hz),
                format!("--live-tf-hz={}", self.live_tf_hz),
            ],
            None => Vec::new(),
        }
    }
}

impl HilArgs {
    /// Loads the scenario, applies the overrides, validates the result (an error names the
    /// option when an option set the bad value) and loads its robot.
    pub fn load(&self) -> Result<(Scenario, RobotDescription, PathBuf), ConfigError> {
        let (mut scenario, origin) = scenario::load_scenario(self.scenario.as_deref())?;
        self.apply_overrides(&mut scenario);
        scenario
            .validate()
            .map_err(|e| self.name_the_option(e).in_file(&origin))?;
        self.check_names().map_err(|e| e.in_file(&origin))?;
        let robot = scenario.load_robot()?;
        if robot.dof() > crate::wire::MAX_JOINTS {
            return Err(ConfigError::Unsupported {
                file: origin.clone(),
                what: format!(
                    "{} joints over the wire (ABI v{} carries 1 to {})",
                    robot.dof(),
                    crate::wire::ABI_VERSION,
                    crate::wire::MAX_JOINTS
                ),
            });
        }
        Ok((scenario, robot, origin))
    }

    /// The command-line values replace the scenario's.
    fn apply_overrides(&self, scenario: &mut Scenario) {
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
        if let Some(us) = self.lockstep_spin_us {
            h.lockstep_spin_us = us;
        }
        if self.no_rt {
            *h = h.clone().without_rt();
        }
        if self.plant_cpu.is_some() {
            h.plant_cpu = self.plant_cpu;
        }
        if self.controller_cpu.is_some() {
            h.controller_cpu = self.controller_cpu;
            h.lockstep_same_core = false; // the user's placement wins
        }
        if let Some(d) = self.duration {
            scenario.duration_s = d;
        }
    }

    /// A validation error on a field that an option set is reported under the option's name.
    fn name_the_option(&self, e: config::FieldError) -> config::FieldError {
        let overridden = [
            ("duration_s", "--duration", self.duration.is_some()),
            (
                "hil.deadline_us",
                "--deadline-us",
                self.deadline_us.is_some(),
            ),
            (
                "hil.required_compliance_percent",
                "--require",
                self.require.is_some(),
            ),
            (
                "hil.lockstep_spin_us",
                "--lockstep-spin-us",
                self.lockstep_spin_us.is_some(),
            ),
        ];
        overridden
            .iter()
            .filter(|(_, _, set)| *set)
            .fold(e, |e, (field, flag, _)| e.set_by(field, flag))
    }

    /// `--prefix` and `--domain` are valid iceoryx2 name parts.
    fn check_names(&self) -> Result<(), config::FieldError> {
        let invalid = |field: &str, value: &str, reason: String| config::FieldError {
            field: field.into(),
            value: format!("{value:?}"),
            reason,
        };
        crate::wire::validate_prefix(self.prefix())
            .map_err(|reason| invalid("--prefix", self.prefix(), reason))?;
        crate::transport::domain_config(&self.domain)
            .map_err(|reason| invalid("--domain", &self.domain, reason))?;
        Ok(())
    }

    /// [`HilArgs::load`] for a HIL binary: on bad input prints `tool: error: ...` and gives
    /// the exit code to return.
    pub fn load_or_exit(&self, tool: &str) -> Result<Loaded, std::process::ExitCode> {
        self.load()
            .map(|(scenario, robot, origin)| Loaded {
                scenario,
                robot,
                origin,
            })
            .map_err(|e| bad_input(tool, &e))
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
        push(
            "--lockstep-spin-us",
            self.lockstep_spin_us.map(|d| d.to_string()),
        );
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

/// A scenario loaded with its overrides, and its robot.
pub struct Loaded {
    pub scenario: Scenario,
    pub robot: RobotDescription,
    /// The scenario file's name, for messages.
    pub origin: PathBuf,
}

impl Loaded {
    /// Builds the plant and controller for the robot's `N` joints (see
    /// [`crate::with_dof!`]); on bad input prints `tool: error: ...` and gives the exit code.
    pub fn build<const N: usize>(
        self,
        tool: &str,
    ) -> Result<(Scenario, crate::scenario::SimSetup<N>), std::process::ExitCode> {
        let setup = crate::scenario::build_for::<N>(&self.scenario, self.robot, &self.origin)
            .map_err(|e| bad_input(tool, &e))?;
        Ok((self.scenario, setup))
    }

    /// The exit for a joint count [`crate::with_dof!`] has no code for (load refuses it
    /// first; this keeps the message if that ever changes).
    pub fn unsupported_dof(&self, tool: &str) -> std::process::ExitCode {
        let what = format!(
            "{}: {} joints (armhil handles 1 to {})",
            self.origin.display(),
            self.robot.dof(),
            crate::dispatch::MAX_DOF
        );
        bad_input(tool, &what)
    }
}

fn bad_input(tool: &str, e: &dyn std::fmt::Display) -> std::process::ExitCode {
    crate::note!("{tool}: error: {e}");
    std::process::ExitCode::from(exit::BAD_INPUT)
}

/// Where runs of `scenario` go without `--out`: `out/<scenario>-hil/<run id>/`.
pub fn default_out_parent(scenario: &Scenario) -> PathBuf {
    PathBuf::from("out").join(format!("{}-hil", scenario.name))
}

/// The exit codes (one table for every binary: `crate::exit_code`).
pub use crate::exit_code as exit;
