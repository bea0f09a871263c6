//! `armhil`: the command-line front end.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use armhil::config::{self, ConfigError};
use armhil::eval;

use armhil::hil_args;
mod run_command;
mod sim_command;

#[derive(Parser)]
#[command(
    name = "armhil",
    version,
    about = "Hardware-in-the-loop simulator for robot arms"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario as hardware-in-the-loop: armhil-plant and armhil-controller as separate
    /// processes over iceoryx2 (pinned to cores 0 and 1 by default), then print the report.
    Run {
        #[command(flatten)]
        hil: hil_args::HilArgs,
        /// Output folder (new or empty); default a new out/<scenario>-hil/<run id>/, with
        /// out/<scenario>-hil/latest pointing to the newest complete run.
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        live: hil_args::LiveArgs,
    },
    /// Simulate a scenario offline (plant and controller in one process, as fast as possible)
    /// and write trajectory.csv, summary.json and PNG plots.
    Sim {
        /// Scenario file (configs/scenarios/*.toml); the built-in ctc_friction scenario
        /// (computed torque on the IRB 120 with friction, the paper's Fig. 10) when absent.
        scenario: Option<PathBuf>,
        /// Override the scenario's duration, s (as `armhil run --duration`).
        #[arg(long, allow_negative_numbers = true)]
        duration: Option<f64>,
        /// Output folder (created); default out/<scenario name>.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Skip the PNG plots.
        #[arg(long)]
        no_plots: bool,
    },
    /// Evaluate kinematics and dynamics of a model for a list of states (JSON out on stdout:
    /// T06 for a D-H table, T_tip for a URDF, M, g, c_qd, nle, C, rnea_tau, aba_qdd, energies).
    Eval {
        /// Robot description: a .toml D-H config or a .urdf file.
        #[arg(long)]
        model: PathBuf,
        /// JSON array of states {q, qd, qdd, tau}, or an object with a "samples" array.
        #[arg(long)]
        states: PathBuf,
        /// Gravity in the root frame, m/s^2 (default: the TOML file's; 0,0,-9.81 for a URDF).
        #[arg(long, value_parser = config::parse_gravity, allow_hyphen_values = true)]
        gravity: Option<[f64; 3]>,
        /// The URDF link reported as T_tip (default: the child link of the last moving joint).
        #[arg(long)]
        tip: Option<String>,
        /// Hold a URDF joint fixed: NAME (at 0) or NAME=POSITION (rad or m); repeatable.
        #[arg(long = "lock")]
        lock_joints: Vec<config::LockedJoint>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Eval {
            model,
            states,
            gravity,
            tip,
            lock_joints,
        } => run_eval(
            &model,
            &states,
            &config::LoadOptions {
                lock_joints,
                gravity,
                tip,
            },
        ),
        Command::Run { hil, out, live } => run_command::run(&hil, out.as_deref(), &live),
        Command::Sim {
            scenario,
            duration,
            out,
            no_plots,
        } => sim_command::run(scenario.as_deref(), duration, out.as_deref(), !no_plots),
    }
}

pub(crate) fn bad_input(message: impl std::fmt::Display) -> ExitCode {
    armhil::note!("armhil: error: {message}");
    ExitCode::from(armhil::exit_code::BAD_INPUT)
}

fn run_eval(
    model_path: &std::path::Path,
    states_path: &std::path::Path,
    options: &config::LoadOptions,
) -> ExitCode {
    let description = match config::load_description_with(model_path, options) {
        Ok(d) => d,
        Err(e) => return bad_input(e),
    };
    let text = match config::read_input_file(states_path) {
        Ok(t) => t,
        Err(e) => return bad_input(e),
    };
    let dof = description.dof();
    let pose_field = match description.tip_link {
        None => eval::PoseField::T06,
        Some(_) => eval::PoseField::Tip,
    };
    let states = match eval::parse_states(&text, dof) {
        Ok(s) => s,
        Err(e) => return bad_input(format!("{}: {e}", states_path.display())),
    };
    let results = armhil::with_dof!(dof, N => {
        match description.into_model::<N>() {
            Ok(model) => eval::evaluate_all(&model, &states, pose_field),
            Err(e) => return bad_input(e.in_file(model_path)),
        }
    }, else return bad_input(ConfigError::Unsupported {
        file: model_path.to_path_buf(),
        what: format!("{dof} joints (armhil handles 1 to {})", armhil::dispatch::MAX_DOF),
    }));
    match serde_json::to_string(&results) {
        Ok(json) => {
            armhil::say!("{json}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            armhil::note!("armhil: error: cannot serialise results: {e}");
            ExitCode::FAILURE
        }
    }
}
