//! armhil-controller: the scenario's controller as its own process, answering the plant.

use std::process::ExitCode;

use clap::Parser;

use armhil::hil_args;

use armhil::hil::FaultInjection;
use armhil::transport::Wakeup;
use hil_args::{exit, HilArgs};

/// Run the scenario's built-in controller (computed torque, PD + gravity, open loop) against
/// an armhil-plant on the same prefix. Exits when the plant finishes, dies or stalls.
#[derive(Parser)]
#[command(name = "armhil-controller", version)]
struct Cli {
    #[command(flatten)]
    hil: HilArgs,
    /// Misbehave on purpose (tests): nan:TICK, inf:TICK, huge:TICK, old-seq:TICK,
    /// stall:TICK:MS, abort:TICK, flood:TICK, future-seq:TICK.
    #[arg(long)]
    inject: Option<FaultInjection>,
    /// Wake-up services: futex (armhil's, the default) or stock (iceoryx2's ipc events, as a
    /// raw iceoryx2 peer uses them; for comparisons). The plant serves both.
    #[arg(long, value_enum, default_value = "futex")]
    wakeup: Wakeup,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    armhil::timing::install_stop_handler();
    let loaded = match cli.hil.load_or_exit("armhil-controller") {
        Ok(x) => x,
        Err(code) => return code,
    };
    armhil::with_dof!(loaded.robot.dof(), N => run::<N>(&cli, loaded), else loaded.unsupported_dof("armhil-controller"))
}

/// The controller of an `N`-joint arm.
fn run<const N: usize>(cli: &Cli, loaded: hil_args::Loaded) -> ExitCode {
    let (scenario, mut setup) = match loaded.build::<N>("armhil-controller") {
        Ok(x) => x,
        Err(code) => return code,
    };
    let options = armhil::hil::ControllerRunOptions {
        domain: cli.hil.domain.clone(),
        prefix: cli.hil.prefix().to_string(),
        hil: scenario.hil.clone(),
        inject: cli.inject,
        run_token: cli.hil.run_token,
        wakeup: cli.wakeup,
    };
    match armhil::hil::run_controller(&mut setup.controller, &options) {
        Ok(outcome) => {
            let (message, is_error) = outcome.describe(&options.prefix, &options.hil);
            armhil::note!("armhil-controller: {message}");
            ExitCode::from(if is_error { exit::PEER } else { exit::OK })
        }
        Err(e) => {
            armhil::note!("armhil-controller: error: {e}");
            ExitCode::from(exit::BAD_INPUT)
        }
    }
}
