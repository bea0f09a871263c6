//! `armhil run`: start armhil-plant and armhil-controller, wait for both, pass the report on.

use std::os::fd::{AsRawFd, FromRawFd, OwnedFd};
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitCode, ExitStatus};
use std::time::Duration;

use armhil::hil_args::{exit, HilArgs, LiveArgs};

fn sibling(name: &str) -> PathBuf {
    let exe = std::env::current_exe().unwrap_or_else(|_| PathBuf::from(name));
    exe.parent()
        .map_or_else(|| PathBuf::from(name), |dir| dir.join(name))
}

/// Starts a child that gets SIGTERM (and so brakes, flushes and exits) when `armhil run`
/// dies, even by `kill -9`.
fn spawn(name: &str, args: &[std::ffi::OsString]) -> Result<Child, String> {
    let path = sibling(name);
    let parent = std::process::id() as libc::pid_t;
    let mut command = Command::new(&path);
    command.args(args);
    // SAFETY: prctl, getppid and raise are async-signal-safe; nothing is allocated.
    unsafe {
        command.pre_exec(move || {
            libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM);
            if libc::getppid() != parent {
                libc::raise(libc::SIGTERM); // the parent died before prctl took effect
            }
            Ok(())
        });
    }
    command.spawn().map_err(|e| {
        format!(
            "cannot start {}: {e} (build it with `cargo build --release`)",
            path.display()
        )
    })
}

/// A pidfd of `child` (Linux 5.3 and later): it becomes readable when the child exits.
/// `None` where the kernel has none; the wait then falls back to its time slice.
fn pidfd(child: &Child) -> Option<OwnedFd> {
    // SAFETY: pidfd_open(2) on our own child's pid, no flags.
    let fd = unsafe { libc::syscall(libc::SYS_pidfd_open, child.id() as libc::pid_t, 0u32) };
    // SAFETY: a descriptor the kernel just returned, owned by nobody else.
    (fd >= 0).then(|| unsafe { OwnedFd::from_raw_fd(fd as i32) })
}

/// Longest sleep between two looks at the children: it bounds how late a SIGTERM that
/// arrives just before the sleep is passed on, and how late an exit is seen without pidfds.
const WAIT_SLICE: Duration = Duration::from_millis(20);

/// Sleeps until one of `running` exits (its pidfd turns readable), a signal arrives or
/// [`WAIT_SLICE`] passes.
fn wait_for_an_exit<'a>(running: impl Iterator<Item = &'a OwnedFd>) {
    let mut fds: Vec<libc::pollfd> = running
        .map(|fd| libc::pollfd {
            fd: fd.as_raw_fd(),
            events: libc::POLLIN,
            revents: 0,
        })
        .collect();
    // SAFETY: `fds` holds `fds.len()` initialised entries; poll(2) only writes their revents.
    unsafe {
        libc::poll(
            fds.as_mut_ptr(),
            fds.len() as libc::nfds_t,
            WAIT_SLICE.as_millis() as libc::c_int,
        );
    }
}

fn terminate(child: &Child) {
    // SAFETY: plain kill(2) on our own child's pid.
    unsafe {
        libc::kill(child.id() as libc::pid_t, libc::SIGTERM);
    }
}

/// The output folder exists (or is created) and takes files: checked before anything
/// starts, so a bad `--out` is an error at once, not a plant that never comes up.
fn check_output_folder(dir: &Path) -> Result<(), String> {
    let fail = |e: std::io::Error| {
        format!(
            "{}: cannot write the run's output there: {e}",
            dir.display()
        )
    };
    std::fs::create_dir_all(dir).map_err(fail)?;
    let probe = dir.join(format!(".armhil-write-check-{}", std::process::id()));
    std::fs::write(&probe, b"").map_err(fail)?;
    std::fs::remove_file(&probe).map_err(fail)
}

/// How a child ended, for the user, and the code it stands for.
fn outcome(name: &str, status: ExitStatus) -> (u8, Option<String>) {
    match (status.code(), status.signal()) {
        (Some(0), _) => (exit::OK, None),
        (Some(code), _) => (
            code.clamp(1, 255) as u8,
            Some(format!("{name} exited with code {code}")),
        ),
        (None, Some(signal)) => (
            exit::PEER,
            Some(format!("{name} was killed by signal {signal}")),
        ),
        (None, None) => (exit::PEER, Some(format!("{name} ended abnormally"))),
    }
}

/// A fresh nonzero token (the kernel's randomness; the clock if that fails).
fn new_run_token() -> u32 {
    let mut bytes = [0u8; 4];
    let random = std::fs::File::open("/dev/urandom")
        .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut bytes))
        .map(|_| u32::from_ne_bytes(bytes));
    let token = random.unwrap_or_else(|_| {
        (armhil::timing::monotonic_ns() as u32) ^ std::process::id().rotate_left(16)
    });
    token.max(1)
}

/// `armhil run`'s own pairing: its prefix (a private `run-<pid>` unless `--prefix` names
/// one) and a fresh run token that its plant requires of every torque, so that the plant is
/// driven by the controller this run started and by no other.
fn paired(hil: &HilArgs) -> HilArgs {
    let mut hil = hil.clone();
    hil.prefix
        .get_or_insert_with(|| format!("run-{}", std::process::id()));
    hil.run_token = new_run_token();
    hil
}

pub fn run(hil: &HilArgs, out: Option<&Path>, live: &LiveArgs) -> ExitCode {
    let hil = &paired(hil);
    // Validate here first: a bad scenario is reported once, not by both children.
    let scenario = match hil.load() {
        Ok((scenario, _, _)) => scenario,
        Err(e) => return crate::bad_input(e),
    };
    // The plant takes its run folder; checked here first so that a bad --out is an error
    // before anything starts.
    if let Some(dir) = out {
        if let Err(e) = armhil::record::check_usable(dir) {
            return crate::bad_input(e);
        }
    }
    let writable = out.map_or_else(
        || armhil::hil_args::default_out_parent(&scenario),
        Path::to_path_buf,
    );
    if let Err(e) = check_output_folder(&writable) {
        return crate::bad_input(e);
    }
    let holders = armhil::transport::prefix_holders(&hil.domain, hil.prefix());
    if !holders.is_empty() {
        return crate::bad_input(format!(
            "prefix {:?} is in use by {}: stop it or choose another --prefix (without --prefix, `armhil run` uses a private one)",
            hil.prefix(),
            holders.join(", ")
        ));
    }
    armhil::timing::install_stop_handler();
    let mut plant_args = hil.to_args();
    plant_args.extend(live.child_args().into_iter().map(Into::into));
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
    let (plant_exit, controller_exit) = (pidfd(&plant), pidfd(&controller));
    let mut forwarded = false;
    let (mut plant_status, mut controller_status) = (None, None);
    loop {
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
        if plant_status.is_some() && controller_status.is_some() {
            break;
        }
        // Only the children still running: an exited one's pidfd stays readable.
        let running = [
            (&plant_status, &plant_exit),
            (&controller_status, &controller_exit),
        ];
        wait_for_an_exit(
            running
                .into_iter()
                .filter(|(status, _)| status.is_none())
                .filter_map(|(_, fd)| fd.as_ref()),
        );
    }
    let (plant_code, plant_note) = outcome("armhil-plant", plant_status.expect("waited"));
    let (controller_code, controller_note) =
        outcome("armhil-controller", controller_status.expect("waited"));
    for note in [controller_note, plant_note].into_iter().flatten() {
        armhil::note!("armhil run: {note}");
    }
    // The plant's verdict, unless the plant passed and its controller did not end well.
    ExitCode::from(if plant_code == exit::OK && controller_code != exit::OK {
        exit::PEER
    } else {
        plant_code
    })
}
