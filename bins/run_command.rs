//! `armhil run`: start armhil-plant and armhil-controller, wait for both, pass the report on.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitCode};
use std::time::Duration;

use crate::hil_args::{exit, HilArgs};

fn sibling(name: &str) -> PathBuf {
    let exe = std::env::current_exe().unwrap_or_else(|_| PathBuf::from(name));
    exe.parent()
        .map_or_else(|| PathBuf::from(name), |dir| dir.join(name))
}

fn spawn(name: &str, args: &[std::ffi::OsString]) -> Result<Child, String> {
    let path = sibling(name);
    Command::new(&path).args(args).spawn().map_err(|e| {
        format!(
            "cannot start {}: {e} (build it with `cargo build --release`)",
            path.display()
        )
    })
}

fn terminate(child: &Child) {
    // SAFETY: plain kill(2) on our own child's pid.
    unsafe {
        libc::kill(child.id() as libc::pid_t, libc::SIGTERM);
    }
}

pub fn run(hil: &HilArgs, out: Option<&Path>) -> ExitCode {
    // Validate here first: a bad scenario is reported once, not by both children.
    if let Err(e) = hil.load() {
        return crate::bad_input(e);
    }
    armhil::timing::install_stop_handler();
    let mut plant_args = hil.to_args();
    if let Some(out) = out {
        plant_args.extend(["--out".into(), out.into()]);
    }
    let mut plant = match spawn("armhil-plant", &plant_args) {
        Ok(c) => c,
        Err(e) => return crate::bad_input(e),
    };
    let mut controller = match spawn("armhil-controller", &hil.to_args()) {
        Ok(c) => c,
        Err(e) => {
            terminate(&plant);
            let _ = plant.wait();
            return crate::bad_input(e);
        }
    };
    let mut forwarded = false;
    let (mut plant_status, mut controller_status) = (None, None);
    while plant_status.is_none() || controller_status.is_none() {
        if armhil::timing::stop_requested() && !forwarded {
            // SIGINT from a terminal reaches the children too; SIGTERM to us is passed on.
            for child in [&plant, &controller] {
                terminate(child);
            }
            forwarded = true;
        }
        if plant_status.is_none() {
            plant_status = plant.try_wait().ok().flatten();
        }
        if controller_status.is_none() {
            controller_status = controller.try_wait().ok().flatten();
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let plant_code = plant_status.and_then(|s| s.code()).unwrap_or(1);
    let controller_code = controller_status.and_then(|s| s.code()).unwrap_or(1);
    if controller_code != 0 {
        eprintln!("armhil run: armhil-controller exited with code {controller_code}");
    }
    if plant_code != 0 {
        eprintln!("armhil run: armhil-plant exited with code {plant_code}");
    }
    ExitCode::from(if plant_code == 0 && controller_code != 0 {
        exit::PEER
    } else {
        plant_code as u8
    })
}
