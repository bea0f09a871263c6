//! Drop-in controllers in C, C++, Rust and Python, each against armhil-plant: lockstep runs
//! track exactly as the built-in Rust controller does; realtime runs produce a deadline
//! report; a peer with the wrong payload type or size gets a clear error, not a hang.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use serde_json::Value;

static SERIAL: Mutex<()> = Mutex::new(());

/// target/release (the test binary lives in target/release/deps).
fn target_dir() -> PathBuf {
    std::env::current_exe()
        .unwrap()
        .parent()
        .unwrap()
        .parent()
        .unwrap()
        .to_path_buf()
}

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

struct Run {
    domain: String,
    prefix: String,
    out: PathBuf,
}

impl Run {
    fn new(tag: &str) -> Self {
        let out = std::env::temp_dir().join(format!("armhil-ext-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        std::fs::create_dir_all(&out).unwrap();
        Run {
            domain: format!("aext{}{tag}_", std::process::id()),
            prefix: format!("ext-{tag}"),
            out,
        }
    }

    fn plant(&self, mode: &str) -> Child {
        Command::new(env!("CARGO_BIN_EXE_armhil-plant"))
            .args([
                "--domain",
                &self.domain,
                "--prefix",
                &self.prefix,
                "--no-rt",
                "--require",
                "0",
                "--mode",
                mode,
            ])
            .arg("--out")
            .arg(self.out.join("plant"))
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    }

    fn report(&self) -> Value {
        serde_json::from_str(&std::fs::read_to_string(self.out.join("plant/report.json")).unwrap())
            .unwrap()
    }

    fn cleanup(&self) {
        armhil::transport::cleanup_dead_nodes(&self.domain);
        armhil::transport::remove_domain(&self.domain);
        let leftovers: Vec<_> = std::fs::read_dir("/dev/shm")
            .unwrap()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().starts_with(&self.domain))
            .map(|e| e.path())
            .collect();
        assert!(leftovers.is_empty(), "left in /dev/shm: {leftovers:?}");
        let _ = std::fs::remove_dir_all(&self.out);
    }
}

fn finish(mut child: Child, limit: Duration) -> Output {
    let started = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if started.elapsed() > limit {
            let _ = child.kill();
            let out = child.wait_with_output().unwrap();
            panic!(
                "timed out; stderr:\n{}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

/// Max |e| after 0.5 s per joint of the built-in controller offline (the reference).
fn builtin_errors() -> Vec<f64> {
    let mut setup =
        armhil::sim::load::<6>(&repo().join("configs/scenarios/ctc_friction.toml")).unwrap();
    let record = armhil::sim::simulate(
        &mut setup.plant,
        &mut setup.controller,
        &setup.settings,
        &mut |_| {},
    );
    armhil::sim::RunSummary::of(&record)
        .max_abs_error_after_0p5s_rad
        .unwrap()
}

fn compile_c(out: &Path) -> PathBuf {
    let exe = out.join("ctc_controller_c");
    let lib = target_dir();
    let status = Command::new("gcc")
        .args(["-O2", "-Wall", "-Wextra", "-Werror", "-o"])
        .arg(&exe)
        .arg(repo().join("examples/c/ctc_controller.c"))
        .arg(format!("-I{}", repo().join("include").display()))
        .arg(format!("-L{}", lib.display()))
        .arg("-larmhil")
        .arg(format!("-Wl,-rpath,{}", lib.display()))
        .arg("-lm")
        .status()
        .expect("gcc runs");
    assert!(status.success(), "gcc failed");
    exe
}

fn compile_cpp(out: &Path) -> PathBuf {
    let exe = out.join("hold_controller_cpp");
    let lib = target_dir();
    let status = Command::new("g++")
        .args(["-std=c++17", "-O2", "-Wall", "-Werror", "-o"])
        .arg(&exe)
        .arg(repo().join("examples/cpp/hold_controller.cpp"))
        .arg(format!("-I{}", repo().join("include").display()))
        .arg(format!("-L{}", lib.display()))
        .arg("-larmhil")
        .arg(format!("-Wl,-rpath,{}", lib.display()))
        .status()
        .expect("g++ runs");
    assert!(status.success(), "g++ failed");
    exe
}

fn python(script: &Path, args: &[&str]) -> Command {
    let mut cmd = Command::new("python3");
    cmd.arg(script)
        .args(args)
        .env("PYTHONPATH", repo().join("python"))
        .env("ARMHIL_LIB", target_dir().join("libarmhil.so"));
    cmd
}

/// Runs `controller` against a plant in `mode` and returns the plant's report.
fn against_plant(run: &Run, mode: &str, mut controller: Command) -> Value {
    let plant = run.plant(mode);
    let c = finish(
        controller
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
        Duration::from_secs(120),
    );
    let p = finish(plant, Duration::from_secs(120));
    assert!(
        c.status.success(),
        "controller failed: {}",
        String::from_utf8_lossy(&c.stderr)
    );
    assert!(
        p.status.success(),
        "plant failed: {}",
        String::from_utf8_lossy(&p.stderr)
    );
    run.report()
}

fn assert_tracks_like_builtin(report: &Value, label: &str) {
    let builtin = builtin_errors();
    let got: Vec<f64> = report["plant"]["max_abs_error_after_0p5s_rad"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    for (j, (a, b)) in got.iter().zip(&builtin).enumerate() {
        assert!(
            (a - b).abs() <= 1e-9 * b.max(1e-3),
            "{label} joint {}: {a} vs built-in {b}",
            j + 1
        );
    }
    assert_eq!(report["missed"], 0, "{label}: lockstep never misses");
    assert_eq!(report["ticks"], 2001);
}

fn controller_modes(label: &str, make: &dyn Fn(&Run) -> Command) {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let run = Run::new(&format!("{label}l"));
    let report = against_plant(&run, "lockstep", make(&run));
    assert_tracks_like_builtin(&report, label);
    run.cleanup();
    let run = Run::new(&format!("{label}r"));
    let report = against_plant(&run, "realtime", make(&run));
    assert_eq!(report["ticks"], 2001);
    assert!(
        report["answered"].as_u64().unwrap() > 1000,
        "{label}: {report}"
    );
    assert!(report["latency"][0]["p50_us"].as_f64().unwrap() > 0.0);
    run.cleanup();
}

#[test]
fn c_controller_tracks_like_the_builtin_one() {
    let tmp = Run::new("cbuild");
    let exe = compile_c(&tmp.out);
    controller_modes("c", &|run| {
        let mut c = Command::new(&exe);
        c.args([&run.prefix, &run.domain]);
        c
    });
    tmp.cleanup();
}

#[test]
fn rust_example_controller_tracks_like_the_builtin_one() {
    let exe = target_dir().join("examples/ctc_controller");
    assert!(
        exe.is_file(),
        "{} not built (cargo test builds examples)",
        exe.display()
    );
    controller_modes("rust", &|run| {
        let mut c = Command::new(&exe);
        c.args([&run.prefix, &run.domain]);
        c
    });
}

#[test]
fn python_controller_tracks_like_the_builtin_one() {
    let script = repo().join("examples/python/ctc_controller.py");
    controller_modes("py", &|run| python(&script, &[&run.prefix, &run.domain]));
}

#[test]
fn cpp_controller_holds_the_arm() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let run = Run::new("cpp");
    let exe = compile_cpp(&run.out);
    let mut c = Command::new(&exe);
    c.args([&run.prefix, &run.domain]);
    let report = against_plant(&run, "lockstep", c);
    // Holding q = 0 from rest under gravity compensation: the arm stays put.
    let final_q = report["plant"]["final_q"].as_array().unwrap();
    assert!(
        final_q.iter().all(|q| q.as_f64().unwrap().abs() < 0.05),
        "{final_q:?}"
    );
    run.cleanup();
}

#[test]
fn python_peer_with_wrong_type_name_or_size_gets_a_clear_error() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let run = Run::new("pywrong");
    let mut plant = run.plant("realtime");
    std::thread::sleep(Duration::from_millis(500)); // the plant creates the v1 services
    let script = run.out.join("wrong.py");
    std::fs::write(
        &script,
        r#"
import ctypes, sys
import armhil.wire as w
from armhil import ArmhilError, Client
kind = sys.argv[3]
class Wrong(w.StateSample):
    if kind == "size":
        _fields_ = [("extra", ctypes.c_double)]
    @staticmethod
    def type_name():
        return "armhil.StateSample.v0" if kind == "name" else "armhil.StateSample.v1"
w.StateSample = Wrong
try:
    Client(sys.argv[1], sys.argv[2])
except ArmhilError as e:
    print(e)
    sys.exit(0)
sys.exit(1)
"#,
    )
    .unwrap();
    for kind in ["name", "size"] {
        let out = finish(
            python(&script, &[&run.prefix, &run.domain, kind])
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap(),
            Duration::from_secs(30),
        );
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "{kind}: {}{}",
            text,
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(text.contains("incompatible payload"), "{kind}: {text}");
    }
    let _ = plant.kill();
    let _ = plant.wait();
    run.cleanup();
}
