//! armhil-plant: the quasi-physical plant at 1 kHz, owning the clock, over iceoryx2.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;

use armhil::hil_args;

use hil_args::{exit, HilArgs};

/// The quasi-physical plant of a scenario at its period (1 kHz), owning the clock; a controller
/// (armhil-controller or your own, see docs/external-controllers.md) connects on the same
/// prefix, before or after the plant starts.
#[derive(Parser)]
#[command(
    name = "armhil-plant",
    version,
    after_help = "The plant's own options: --out DIR (a new or empty folder for trajectory.csv, \
report.json, *.hgrm and latency.png; default a new out/<scenario>-hil/<run id>/), --mode realtime|lockstep (lockstep waits for every \
torque and is bit-identical to `armhil sim`), --duration S (simulated seconds), --live [ADDR] \
(stream the run to Foxglove; run.mcap is written either way, see docs/visualize.md).\n\n\
Exit codes: 0 PASS (deadlines met, plant sane, recording complete), 1 FAIL (compliance below \
--require, bad torques, braked ticks, interrupted, recording failed), 2 bad input, 3 no \
controller came, 4 the plant diverged.\n\n\
Example:\n  armhil-plant --prefix demo --mode lockstep --out out/demo"
)]
struct Cli {
    #[command(flatten)]
    hil: HilArgs,
    /// Output folder (new or empty); default a new out/<scenario>-hil/<run id>/, with
    /// out/<scenario>-hil/latest pointing to the newest complete run.
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    live: hil_args::LiveArgs,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    armhil::timing::install_stop_handler();
    let loaded = match cli.hil.load_or_exit("armhil-plant") {
        Ok(x) => x,
        Err(code) => return code,
    };
    armhil::with_dof!(loaded.robot.dof(), N => run::<N>(&cli, loaded), else loaded.unsupported_dof("armhil-plant"))
}

/// The plant of an `N`-joint arm.
fn run<const N: usize>(cli: &Cli, loaded: hil_args::Loaded) -> ExitCode {
    let (scenario, setup) = match loaded.build::<N>("armhil-plant") {
        Ok(x) => x,
        Err(code) => return code,
    };
    let options = armhil::hil::PlantRunOptions {
        domain: cli.hil.domain.clone(),
        prefix: cli.hil.prefix().to_string(),
        out_dir: cli.out.clone(),
        out_parent: hil_args::default_out_parent(&scenario),
        hil: scenario.hil.clone(),
        run_token: cli.hil.run_token,
        live: cli.live.options(),
    };
    armhil::note!(
        "armhil-plant: {} on prefix {:?}, {:?}, {} s; waiting for a controller",
        scenario.name,
        options.prefix,
        options.hil.mode,
        scenario.duration_s
    );
    match armhil::hil::run_plant(setup.into_plant_side(), &options) {
        Ok(report) => {
            armhil::say!("{}", report.text());
            let folder = std::path::Path::new(&report.recording_path).parent();
            armhil::say!(
                "wrote {}",
                folder.unwrap_or(std::path::Path::new(".")).display()
            );
            ExitCode::from(report.verdict.exit_code())
        }
        Err(e) => {
            armhil::note!("armhil-plant: error: {e}");
            ExitCode::from(match e {
                armhil::hil::HilError::NoController { .. } => exit::PEER,
                armhil::hil::HilError::Io { .. }
                | armhil::hil::HilError::InterruptedBeforeStart { .. } => exit::FAILED,
                _ => exit::BAD_INPUT,
            })
        }
    }
}
