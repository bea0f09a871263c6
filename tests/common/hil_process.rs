//! Plant and controller processes for the HIL tests: each test in its own iceoryx2 domain
//! and prefix, one at a time, checked to leave nothing in /dev/shm or /tmp/iceoryx2.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::Mutex;
use std::time::Duration;

use serde_json::Value;

pub use super::standalone::{finish, stderr};

pub static SERIAL: Mutex<()> = Mutex::new(());

/// An isolated iceoryx2 domain + prefix + output folder for one test.
pub struct Isolation {
    pub domain: String,
    pub prefix: String,
    pub out: PathBuf,
}

impl Isolation {
    pub fn new(tag: &str) -> Self {
        let domain = format!("ahil{}{}_", std::process::id(), tag.replace('-', ""));
        let out = std::env::temp_dir().join(format!("armhil-hil-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        Isolation {
            domain,
            prefix: format!("test-{tag}"),
            out,
        }
    }

    /// Domain and prefix, then `extra`. The real-time settings stay on (pinned to cores 0
    /// and 1, SCHED_FIFO; CI runs as root): the tests assert timing, and only RT scheduling
    /// keeps it on a machine that something else keeps busy. The tests run one pair at a
    /// time (`SERIAL`), so pinned pairs never compete.
    pub fn common_args(&self, extra: &[&str]) -> Vec<String> {
        let mut args = vec![
            "--domain".into(),
            self.domain.clone(),
            "--prefix".into(),
            self.prefix.clone(),
        ];
        args.extend(extra.iter().map(|s| s.to_string()));
        args
    }

    pub fn plant(&self, extra: &[&str]) -> Child {
        self.plant_at(&self.out, extra)
    }

    /// A plant writing its run folder at `out`.
    pub fn plant_at(&self, out: &Path, extra: &[&str]) -> Child {
        let mut args = self.common_args(extra);
        args.extend(["--out".into(), out.display().to_string()]);
        Command::new(env!("CARGO_BIN_EXE_armhil-plant"))
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    }

    /// `armhil run` (plant and controller as its children) writing its run folder at `out`.
    pub fn run_at(&self, out: &Path, extra: &[&str]) -> Child {
        Command::new(env!("CARGO_BIN_EXE_armhil"))
            .arg("run")
            .args(self.common_args(extra))
            .arg("--out")
            .arg(out)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    }

    pub fn controller(&self, extra: &[&str]) -> Child {
        Command::new(env!("CARGO_BIN_EXE_armhil-controller"))
            .args(self.common_args(extra))
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    }

    pub fn report(&self) -> Value {
        serde_json::from_str(
            &std::fs::read_to_string(self.out.join("report.json")).expect("report.json"),
        )
        .unwrap()
    }

    /// Nothing of this domain may remain once its processes are gone.
    pub fn assert_clean(&self) {
        armhil::transport::cleanup_dead_nodes(&self.domain);
        super::domain::remove_domain(&self.domain);
        let mut leftovers = Vec::new();
        for dir in [Path::new("/dev/shm"), Path::new("/tmp/iceoryx2")] {
            collect(dir, &self.domain, &mut leftovers);
        }
        assert!(leftovers.is_empty(), "left behind: {leftovers:?}");
    }
}

fn collect(dir: &Path, needle: &str, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let path = e.path();
        if path.is_dir() {
            collect(&path, needle, out);
        } else if path
            .file_name()
            .is_some_and(|n| n.to_string_lossy().contains(needle))
        {
            out.push(path);
        }
    }
}

impl Drop for Isolation {
    /// Also when a test failed: remove what its domain left (it is this test's alone).
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.out);
        armhil::transport::cleanup_dead_nodes(&self.domain);
        super::domain::remove_domain(&self.domain);
        let mut leftovers = Vec::new();
        for dir in [Path::new("/dev/shm"), Path::new("/tmp/iceoryx2")] {
            collect(dir, &self.domain, &mut leftovers);
        }
        for path in leftovers {
            let _ = std::fs::remove_file(path);
        }
    }
}

/// A 30 s plant and armhil-controller pair on `iso`; after `after`, `signal` goes to the plant.
/// Returns both outputs (plant, controller) once they have exited.
pub fn signalled_run(iso: &Isolation, signal: i32, after: Duration) -> (Output, Output) {
    let plant = iso.plant(&["--require", "0", "--duration", "30"]);
    let controller = iso.controller(&["--duration", "30"]);
    std::thread::sleep(after);
    // SAFETY: signalling our own child.
    unsafe { libc::kill(plant.id() as i32, signal) };
    let limit = Duration::from_secs(120);
    (finish(plant, limit), finish(controller, limit))
}

/// Runs `armhil sim` of the default scenario into `sim_dir` and asserts that the plant's
/// recording `hil_csv` holds the same rows, bit for bit, in the columns both have.
pub fn assert_bit_identical_to_sim(hil_csv: &Path, sim_dir: &Path, label: &str) {
    assert_bit_identical_to_sim_of(None, hil_csv, sim_dir, label)
}

/// The same for a scenario file (None: the built-in default).
pub fn assert_bit_identical_to_sim_of(
    scenario: Option<&Path>,
    hil_csv: &Path,
    sim_dir: &Path,
    label: &str,
) {
    let out = Command::new(env!("CARGO_BIN_EXE_armhil"))
        .arg("sim")
        .args(scenario)
        .args(["--no-plots", "--out"])
        .arg(sim_dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "armhil sim: {}", stderr(&out));
    super::trajectory_csv::assert_rows_bit_identical(
        hil_csv,
        &sim_dir.join("trajectory.csv"),
        label,
    );
}

/// Runs `cmd` (an external controller) under SCHED_FIFO 70 on core 1, like
/// armhil-controller's defaults, when permitted (else as it is).
pub fn realtime(cmd: &mut Command) -> &mut Command {
    use std::os::unix::process::CommandExt;
    // SAFETY: sched_setaffinity and sched_setscheduler are async-signal-safe; their failure
    // (not permitted) is ignored.
    unsafe {
        cmd.pre_exec(|| {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::CPU_SET(1, &mut set);
            libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set);
            let param = libc::sched_param { sched_priority: 70 };
            libc::sched_setscheduler(0, libc::SCHED_FIFO, &param);
            Ok(())
        })
    }
}

/// A realtime run completed with its report: PASS (exit 0) or FAIL (exit 1; on a loaded
/// machine a run may miss deadlines, and then it says so), never anything else, and the exit
/// code says what the report says.
pub fn assert_completed(plant: &Output, report: &Value) {
    let expected = match report["verdict"].as_str() {
        Some("PASS") => 0,
        Some("FAIL") => 1,
        other => panic!("verdict {other:?}: {report}\n{}", stderr(plant)),
    };
    assert_eq!(plant.status.code(), Some(expected), "{}", stderr(plant));
}
