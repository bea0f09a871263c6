//! Drop-in controllers in C, C++, Rust and Python, each against armhil-plant: lockstep runs
//! track exactly as the built-in Rust controller does; realtime runs produce a deadline
//! report; a peer with the wrong payload type or size gets a clear error, not a hang.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use common::hil_process::{assert_bit_identical_to_sim, finish, stderr, Isolation, SERIAL};
use serde_json::Value;

const LIMIT: Duration = Duration::from_secs(120);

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

fn compile_c(out: &Path) -> PathBuf {
    common::standalone::compile_c_example(repo(), &target_dir(), out)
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
    let mut cmd = Command::new(common::python::interpreter());
    cmd.arg(script)
        .args(args)
        .env("PYTHONPATH", repo().join("python"))
        .env("ARMHIL_LIB", target_dir().join("libarmhil.so"));
    cmd
}

/// Runs `controller` against a plant in `mode` and returns the plant's report.
fn against_plant(iso: &Isolation, mode: &str, mut controller: Command) -> Value {
    let plant = iso.plant(&["--require", "0", "--mode", mode]);
    let c = finish(
        common::hil_process::realtime(&mut controller)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
        LIMIT,
    );
    let p = finish(plant, LIMIT);
    assert!(c.status.success(), "controller failed: {}", stderr(&c));
    let report = iso.report();
    // Lockstep passes; realtime completes, and how many deadlines a controller makes (a
    // Python one answers in ~140 us median) is its measurement: PASS or FAIL, said by both
    // the report and the exit code.
    let expected = match report["verdict"].as_str() {
        Some("PASS") => 0,
        Some("FAIL") if mode == "realtime" => 1,
        other => panic!("plant verdict {other:?}: {}", stderr(&p)),
    };
    assert_eq!(p.status.code(), Some(expected), "plant: {}", stderr(&p));
    report
}

/// Lockstep: the recording equals the built-in controller's offline run bit for bit;
/// realtime: a complete run with a deadline report.
fn controller_modes(label: &str, make: &dyn Fn(&Isolation) -> Command) {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new(&format!("ext{label}l"));
    let report = against_plant(&iso, "lockstep", make(&iso));
    assert_eq!(report["missed"], 0, "{label}: lockstep never misses");
    assert_eq!(report["ticks"], 2001);
    assert_bit_identical_to_sim(&iso.out.join("trajectory.csv"), &iso.out.join("sim"), label);
    iso.assert_clean();
    let iso = Isolation::new(&format!("ext{label}r"));
    let report = against_plant(&iso, "realtime", make(&iso));
    assert_eq!(report["ticks"], 2001);
    assert!(
        report["answered"].as_u64().unwrap() > 1000,
        "{label}: {report}"
    );
    assert!(report["latency"][0]["p50_us"].as_f64().unwrap() > 0.0);
    iso.assert_clean();
}

/// The example's command line: PREFIX DOMAIN.
fn example(exe: &Path, iso: &Isolation) -> Command {
    let mut c = Command::new(exe);
    c.args([&iso.prefix, &iso.domain]);
    c
}

#[test]
fn c_controller_tracks_like_the_builtin_one() {
    let build = tempdir("cbuild");
    let exe = compile_c(&build);
    controller_modes("c", &|iso| example(&exe, iso));
    let _ = std::fs::remove_dir_all(build);
}

#[test]
fn rust_example_controller_tracks_like_the_builtin_one() {
    let exe = target_dir().join("examples/ctc_controller");
    assert!(
        exe.is_file(),
        "{} not built (cargo test builds examples)",
        exe.display()
    );
    controller_modes("rust", &|iso| example(&exe, iso));
}

#[test]
fn python_controller_tracks_like_the_builtin_one() {
    let script = repo().join("examples/python/ctc_controller.py");
    controller_modes("py", &|iso| python(&script, &[&iso.prefix, &iso.domain]));
}

#[test]
fn cpp_controller_holds_the_arm() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let build = tempdir("cppbuild");
    let exe = compile_cpp(&build);
    let iso = Isolation::new("extcpp");
    let report = against_plant(&iso, "lockstep", example(&exe, &iso));
    // Holding q = 0 from rest under gravity compensation: the arm stays put.
    let final_q = report["plant"]["final_q"].as_array().unwrap();
    assert!(
        final_q.iter().all(|q| q.as_f64().unwrap().abs() < 0.05),
        "{final_q:?}"
    );
    iso.assert_clean();
    let _ = std::fs::remove_dir_all(build);
}

/// A scratch folder of this test process.
fn tempdir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("armhil-ext-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs a Python script (written to a scratch file) with PREFIX DOMAIN EXTRA... and returns
/// its output.
fn run_python(iso: &Isolation, code: &str, extra: &[&str]) -> std::process::Output {
    let dir = tempdir(&format!("py{}", iso.prefix));
    let script = dir.join("peer.py");
    std::fs::write(&script, code).unwrap();
    let mut args = vec![iso.prefix.as_str(), iso.domain.as_str()];
    args.extend_from_slice(extra);
    let out = finish(
        python(&script, &args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
        Duration::from_secs(30),
    );
    let _ = std::fs::remove_dir_all(dir);
    out
}

/// A raw iceoryx2 peer (the wheel, no armhil module) that creates `armhil/PREFIX/state` with
/// the payload and settings of `creation` (Python: `SERVICE` is the builder, `w` is
/// armhil.wire) and holds it until killed; returns once the service exists.
struct Squatter {
    process: std::process::Child,
    dir: PathBuf,
}

impl Squatter {
    fn start(iso: &Isolation, tag: &str, creation: &str) -> Squatter {
        let dir = tempdir(tag);
        let script = dir.join("squat.py");
        std::fs::write(
            &script,
            format!(
                r#"
import ctypes, sys, time
import iceoryx2 as iox
import armhil.wire as w
config = iox.config.default()
config.global_cfg.prefix = iox.FileName.new(sys.argv[2])
node = iox.NodeBuilder.new().config(config).create(iox.ServiceType.Ipc)
SERVICE = node.service_builder(iox.ServiceName.new(f"armhil/{{sys.argv[1]}}/state"))
service = {creation}
print("created", flush=True)
time.sleep(60)
"#
            ),
        )
        .unwrap();
        let mut process = python(&script, &[&iso.prefix, &iso.domain])
            .stdout(Stdio::piped())
            .spawn()
            .unwrap();
        let mut line = String::new();
        std::io::BufRead::read_line(
            &mut std::io::BufReader::new(process.stdout.as_mut().unwrap()),
            &mut line,
        )
        .unwrap();
        assert_eq!(line.trim(), "created", "the squatter did not start");
        Squatter { process, dir }
    }
}

impl Drop for Squatter {
    fn drop(&mut self) {
        let _ = self.process.kill();
        let _ = self.process.wait();
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

#[test]
fn python_client_refuses_a_peer_with_a_wrong_type_name_or_size() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    for (kind, payload) in [
        // the v1 name on the v2 layout, and the v2 name on a longer layout
        (
            "name",
            "(w.StateSample,), {'type_name': staticmethod(lambda: 'armhil.StateSample.v1')}",
        ),
        (
            "size",
            "(w.StateSample,), {'_fields_': [('extra', ctypes.c_double)]}",
        ),
    ] {
        let iso = Isolation::new(&format!("extpywrong{kind}"));
        let squatter = Squatter::start(
            &iso,
            &format!("wrong{kind}"),
            &format!("SERVICE.publish_subscribe(type('Wrong', {payload})).create()"),
        );
        let out = run_python(
            &iso,
            r#"
import sys
from armhil import ArmhilError, Client
try:
    Client(sys.argv[1], sys.argv[2])
except ArmhilError as e:
    print(e.code, e)
    sys.exit(0)
sys.exit(1)
"#,
            &[],
        );
        drop(squatter);
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "{kind}: {text}{}", stderr(&out));
        assert!(
            text.starts_with("-2 ") // ARMHIL_E_INCOMPATIBLE
                && text.contains("incompatible payload")
                && text.contains("armhil.StateSample.v2, 296 bytes"),
            "{kind}: {text}"
        );
        iso.assert_clean();
    }
}

#[test]
fn a_second_python_controller_on_a_prefix_is_refused() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("extpysecond");
    let out = run_python(
        &iso,
        r#"
import sys
from armhil import ArmhilError, Client
first = Client(sys.argv[1], sys.argv[2])
try:
    Client(sys.argv[1], sys.argv[2])
except ArmhilError as e:
    print(e.code, e)
first.close()
with Client(sys.argv[1], sys.argv[2]):  # the prefix is free again
    print("reconnected")
"#,
        &[],
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}{}", stderr(&out));
    assert!(
        text.starts_with("-4 ") // ARMHIL_E_SECOND_CONTROLLER
            && text.contains("another controller is already connected on prefix")
            && text.trim_end().ends_with("reconnected"),
        "{text}"
    );
    iso.assert_clean();
}

#[test]
fn a_peer_that_created_the_services_with_other_settings_is_named_by_the_plant() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("extsettings");
    // A raw iceoryx2 peer creates the state service with a buffer of 2 (the wire says 4) and
    // holds it while the plant starts.
    let squatter = Squatter::start(
        &iso,
        "settings",
        "SERVICE.publish_subscribe(w.StateSample).subscriber_max_buffer_size(2).create()",
    );
    let p = finish(iso.plant(&["--require", "0"]), LIMIT);
    drop(squatter);
    let text = stderr(&p);
    assert_eq!(p.status.code(), Some(2), "{text}");
    assert!(
        text.contains(
            "other settings than the armhil wire's: subscriber_max_buffer_size (armhil asks for 4)"
        ) && text.contains("docs/wire.md"),
        "{text}"
    );
    iso.assert_clean();
}

/// `pip install ./python` into a fresh venv that has no iceoryx2 wheel: the module is a layer
/// over libarmhil.so, found in `target/release` below the current folder (no ARMHIL_LIB, no
/// PYTHONPATH), and the paper's tracker written with it is the built-in controller bit for bit.
#[test]
fn pip_installed_module_needs_only_libarmhil() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let scratch = tempdir("pipinstall");
    let python =
        common::python::create_venv(&scratch.join("venv"), &[repo().join("python").as_os_str()]);
    let ok = |cmd: &mut Command, what: &str| {
        let out = cmd.output().unwrap();
        assert!(out.status.success(), "{what}: {}", stderr(&out));
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    // A user's folder with the build beside it (as the repository has it).
    let cwd = scratch.join("work");
    std::fs::create_dir_all(&cwd).unwrap();
    std::os::unix::fs::symlink(target_dir().parent().unwrap(), cwd.join("target")).unwrap();
    let installed = |cmd: &mut Command| {
        cmd.current_dir(&cwd)
            .env_remove("ARMHIL_LIB")
            .env_remove("PYTHONPATH");
    };
    let mut probe = Command::new(&python);
    probe.args([
        "-c",
        "import importlib.util, armhil\n\
         print(armhil.__file__)\n\
         print(importlib.util.find_spec('iceoryx2') is None)\n\
         print(armhil.Model().dof)",
    ]);
    installed(&mut probe);
    let probe = ok(&mut probe, "import armhil");
    let lines: Vec<&str> = probe.lines().collect();
    assert!(lines[0].contains("site-packages"), "{probe}");
    assert_eq!(
        lines[1..],
        ["True", "6"],
        "no iceoryx2 wheel; IRB 120 model"
    );
    let iso = Isolation::new("extpip");
    let mut controller = Command::new(&python);
    controller
        .arg(repo().join("examples/python/ctc_controller.py"))
        .args([&iso.prefix, &iso.domain]);
    installed(&mut controller);
    let report = against_plant(&iso, "lockstep", controller);
    assert_eq!(report["ticks"], 2001);
    assert_bit_identical_to_sim(&iso.out.join("trajectory.csv"), &iso.out.join("sim"), "pip");
    iso.assert_clean();
    let _ = std::fs::remove_dir_all(scratch);
}
