//! Two "hosts" on one machine: the plant's iceoryx2 domain and the controller's, joined by two
//! armhil-bridge processes over Zenoh on loopback. Each test has its own domains, prefix,
//! port and output folder, runs alone (`SERIAL`) and leaves nothing in /dev/shm.

#[path = "../../tests/common/domain.rs"]
mod domain;
#[path = "../../tests/common/standalone.rs"]
mod standalone;
#[path = "../../tests/common/trajectory_csv.rs"]
#[allow(dead_code)]
mod trajectory_csv;

use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use serde_json::Value;
use standalone::{finish, stderr};

static SERIAL: Mutex<()> = Mutex::new(());

/// The plant's deadline (µs) in the realtime tests that are about the report, the fault and
/// the resume rather than about meeting the default 500 µs: the whole period. On a loaded
/// host the round trip through two bridges nears 500 µs (360 / 520 µs at p50 / p99 in one CI
/// run), and the resumed run would fault again and again.
const WHOLE_PERIOD_DEADLINE_US: &str = "1000";
const LIMIT: Duration = Duration::from_secs(90);

/// A binary of the workspace: armhil-bridge, and the main package's beside it (the test
/// command builds the whole workspace).
fn bin(name: &str) -> PathBuf {
    let path = Path::new(env!("CARGO_BIN_EXE_armhil-bridge"))
        .parent()
        .unwrap()
        .join(name);
    assert!(
        path.exists(),
        "{} is missing: build the workspace first (cargo build --release --workspace)",
        path.display()
    );
    path
}

/// A free loopback port (bound, then released for the bridge to take).
fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// The two hosts of one test.
struct Hosts {
    plant_domain: String,
    controller_domain: String,
    prefix: String,
    port: u16,
    out: PathBuf,
    /// Every process started, killed when the test ends (a failed test leaves none running).
    children: Mutex<Vec<u32>>,
    /// One test's hosts at a time (the plants and controllers pin the same two cores).
    _serial: std::sync::MutexGuard<'static, ()>,
}

impl Hosts {
    fn new(tag: &str) -> Self {
        let serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        let pid = std::process::id();
        let out = std::env::temp_dir().join(format!("armhil-bridge-{tag}-{pid}"));
        let _ = std::fs::remove_dir_all(&out);
        std::fs::create_dir_all(&out).unwrap();
        Hosts {
            plant_domain: format!("abrp{pid}{tag}_"),
            controller_domain: format!("abrc{pid}{tag}_"),
            prefix: format!("bridge-{tag}"),
            port: free_port(),
            out,
            children: Mutex::new(Vec::new()),
            _serial: serial,
        }
    }

    fn started(&self, child: Child) -> Child {
        self.children.lock().unwrap().push(child.id());
        child
    }

    fn endpoint(&self) -> String {
        format!("tcp/127.0.0.1:{}", self.port)
    }

    /// The plant-side bridge (it connects; the controller-side one listens, so that a
    /// restarted plant-side bridge needs no port of its own).
    fn plant_bridge(&self) -> Child {
        self.bridge("plant", &self.plant_domain, "--connect", "plant")
    }

    /// Both bridges: the controller side (listening) first.
    fn bridges(&self) -> Bridges {
        let controller = self.controller_bridge();
        Bridges {
            plant: self.plant_bridge(),
            controller,
        }
    }

    fn controller_bridge(&self) -> Child {
        self.bridge(
            "controller",
            &self.controller_domain,
            "--listen",
            "controller",
        )
    }

    fn bridge(&self, side: &str, domain: &str, how: &str, name: &str) -> Child {
        Command::new(bin("armhil-bridge"))
            .args(["--side", side, "--domain", domain, "--prefix", &self.prefix])
            .args([how, &self.endpoint()])
            .args(["--progress-s", "0", "--summary-json"])
            .arg(self.summary_path(name))
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .map(|child| self.started(child))
            .unwrap()
    }

    fn plant(&self, extra: &[&str]) -> Child {
        self.plant_at("run", extra)
    }

    /// A plant writing its run folder at `<out>/<folder>` (a folder serves one run).
    fn plant_at(&self, folder: &str, extra: &[&str]) -> Child {
        Command::new(bin("armhil-plant"))
            .args(["--domain", &self.plant_domain, "--prefix", &self.prefix])
            .arg("--out")
            .arg(self.out.join(folder))
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map(|child| self.started(child))
            .unwrap()
    }

    fn controller(&self, extra: &[&str]) -> Child {
        Command::new(bin("armhil-controller"))
            .args([
                "--domain",
                &self.controller_domain,
                "--prefix",
                &self.prefix,
            ])
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map(|child| self.started(child))
            .unwrap()
    }

    /// Where the bridge called `name` ("plant", "controller") writes its summary on exit.
    fn summary_path(&self, name: &str) -> PathBuf {
        self.out.join(format!("{name}-bridge.json"))
    }

    /// The summary of the bridge called `name`, once it has stopped.
    fn bridge_summary(&self, name: &str) -> Value {
        serde_json::from_str(&std::fs::read_to_string(self.summary_path(name)).unwrap()).unwrap()
    }

    fn report(&self) -> Value {
        let text = std::fs::read_to_string(self.out.join("run/report.json")).expect("report.json");
        serde_json::from_str(&text).unwrap()
    }
}

impl Drop for Hosts {
    fn drop(&mut self) {
        for pid in self.children.lock().unwrap().drain(..) {
            // SAFETY: plain syscalls on a pid; only a child not yet reaped (waitpid says it is
            // still ours and running) is killed, never a process that took a reaped pid.
            unsafe {
                if libc::waitpid(pid as i32, std::ptr::null_mut(), libc::WNOHANG) == 0 {
                    libc::kill(pid as i32, libc::SIGKILL);
                    libc::waitpid(pid as i32, std::ptr::null_mut(), 0);
                }
            }
        }
        let _ = std::fs::remove_dir_all(&self.out);
        for domain in [&self.plant_domain, &self.controller_domain] {
            armhil::transport::cleanup_dead_nodes(domain);
            domain::remove_domain(domain);
            for dir in ["/dev/shm", "/tmp/iceoryx2"] {
                remove_matching(Path::new(dir), domain);
            }
        }
    }
}

fn remove_matching(dir: &Path, needle: &str) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            remove_matching(&path, needle);
        } else if path
            .file_name()
            .is_some_and(|n| n.to_string_lossy().contains(needle))
        {
            let _ = std::fs::remove_file(path);
        }
    }
}

/// The two bridges of a test.
struct Bridges {
    plant: Child,
    controller: Child,
}

impl Bridges {
    /// Stops both (each must exit 0); returns their stderr, plant side first.
    fn stop(self) -> (String, String) {
        (stderr(&stop(self.plant)), stderr(&stop(self.controller)))
    }
}

/// SIGINT to a bridge, then its output (it must stop cleanly, exit 0).
fn stop(bridge: Child) -> Output {
    // SAFETY: signalling our own child.
    unsafe { libc::kill(bridge.id() as i32, libc::SIGINT) };
    let out = finish(bridge, Duration::from_secs(20));
    assert!(out.status.success(), "bridge: {}", stderr(&out));
    out
}

/// A latency row of the report by name.
fn latency<'a>(report: &'a Value, name: &str) -> &'a Value {
    report["latency"]
        .as_array()
        .unwrap()
        .iter()
        .find(|l| l["name"] == name)
        .unwrap_or_else(|| panic!("no {name} row in {report}"))
}

/// Runs `armhil sim` with `scenario_args` (a scenario file and overrides; the default
/// scenario when empty) and asserts that the plant's recording holds its rows bit for bit.
fn assert_bit_identical_to_sim(hosts: &Hosts, run: &str, scenario_args: &[&str]) {
    let sim_dir = hosts.out.join(format!("sim-{run}"));
    let out = Command::new(bin("armhil"))
        .arg("sim")
        .args(scenario_args)
        .args(["--no-plots", "--out"])
        .arg(&sim_dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "armhil sim: {}", stderr(&out));
    let hil_csv = hosts.out.join(run).join("trajectory.csv");
    trajectory_csv::assert_rows_bit_identical(&hil_csv, &sim_dir.join("trajectory.csv"), run);
}

#[test]
fn lockstep_through_two_bridges_is_bit_identical_to_the_offline_run() {
    let hosts = Hosts::new("lockstep");
    let bridges = hosts.bridges();
    // The run token crosses too: the plant counts only torques that carry it.
    let plant = hosts.plant(&["--mode", "lockstep", "--run-token", "4711"]);
    let controller = hosts.controller(&["--mode", "lockstep", "--run-token", "4711"]);
    let c = finish(controller, LIMIT);
    let p = finish(plant, LIMIT);
    assert!(p.status.success(), "plant: {}", stderr(&p));
    assert!(c.status.success(), "controller: {}", stderr(&c));
    assert_bit_identical_to_sim(&hosts, "run", &[]);
    let report = hosts.report();
    assert_eq!(report["mode"], "lockstep");
    assert_eq!(report["invalid_torques"], 0, "{report}");
    let answered = report["answered"].as_u64().unwrap();
    assert_eq!(answered, 2001);
    assert_eq!(latency(&report, "bridge_remote")["count"], answered);
    let (plant_side, controller_side) = bridges.stop();
    assert!(plant_side.contains("link up"), "{plant_side}");
    let summary = hosts.bridge_summary("plant");
    assert!(
        summary["in"]["relayed"].as_u64().unwrap() >= answered,
        "{summary}"
    );
    assert_eq!(summary["in"]["malformed"], 0);
    assert!(controller_side.contains("far armhil-plant.bridge-lockstep is up"));
}

/// The bridges carry any arm: the Panda (7 joints, wire v2) in lockstep through them is its
/// offline run, bit for bit.
#[test]
fn a_seven_joint_arm_through_two_bridges_is_its_offline_run() {
    let hosts = Hosts::new("panda");
    let bridges = hosts.bridges();
    let panda = repo().join("configs/scenarios/panda_ctc_friction.toml");
    let panda = panda.to_str().unwrap();
    let args = [panda, "--mode", "lockstep", "--duration", "1"];
    let plant = hosts.plant(&args);
    let controller = hosts.controller(&args);
    let c = finish(controller, LIMIT);
    let p = finish(plant, LIMIT);
    assert!(p.status.success(), "plant: {}", stderr(&p));
    assert!(c.status.success(), "controller: {}", stderr(&c));
    assert_bit_identical_to_sim(&hosts, "run", &[panda, "--duration", "1"]);
    let csv = trajectory_csv::read_trajectory_csv(&hosts.out.join("run/trajectory.csv")).unwrap();
    assert!(csv.column("tau7").is_some() && csv.column("q8").is_none());
    let report = hosts.report();
    assert_eq!(report["answered"], 1001, "{report}");
    assert_eq!(report["invalid_torques"], 0, "{report}");
    bridges.stop();
    let summary = hosts.bridge_summary("plant");
    assert_eq!(summary["in"]["malformed"], 0, "{summary}");
}

/// The repository's root (examples, include, python).
fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap()
}

/// The C and Python clients (libarmhil.so) run unchanged on the controller's host: in
/// lockstep each one's run is the offline run, bit for bit.
#[test]
fn the_c_and_python_examples_drive_the_plant_through_the_bridges() {
    let hosts = Hosts::new("clients");
    let lib_dir = bin("libarmhil.so").parent().unwrap().to_path_buf();
    let c_exe = standalone::compile_c_example(repo(), &lib_dir, &hosts.out);
    let mut c = Command::new(&c_exe);
    c.args([&hosts.prefix, &hosts.controller_domain]);
    let mut py = Command::new("python3");
    py.arg(repo().join("examples/python/ctc_controller.py"))
        .args([&hosts.prefix, &hosts.controller_domain])
        .env("PYTHONPATH", repo().join("python"))
        .env("ARMHIL_LIB", bin("libarmhil.so"));
    let bridges = hosts.bridges();
    for (run, mut client) in [("c", c), ("python", py)] {
        let plant = hosts.plant_at(run, &["--mode", "lockstep"]);
        let client = hosts.started(
            client
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap(),
        );
        let c = finish(client, LIMIT);
        let p = finish(plant, LIMIT);
        assert!(p.status.success(), "{run}: plant: {}", stderr(&p));
        assert!(c.status.success(), "{run}: client: {}", stderr(&c));
        assert_bit_identical_to_sim(&hosts, run, &[]);
    }
    bridges.stop();
}

/// A realtime run across the bridges completes with its report, and the report splits the
/// round trip into the hops the plant-side bridge sees. (Whether a loaded 2-core machine
/// keeps a 500 µs deadline through six processes is not what this asserts: `--require 0`.)
#[test]
fn a_realtime_run_through_the_bridges_reports_the_hops() {
    let hosts = Hosts::new("realtime");
    let bridges = hosts.bridges();
    let plant = hosts.plant(&[
        "--duration",
        "3",
        "--require",
        "0",
        "--deadline-us",
        WHOLE_PERIOD_DEADLINE_US,
    ]);
    let controller = hosts.controller(&[]);
    std::thread::sleep(Duration::from_secs(1));
    let threads = [&bridges.plant, &bridges.controller].map(|b| thread_policies(b.id()));
    let c = finish(controller, LIMIT);
    let p = finish(plant, LIMIT);
    assert!(c.status.success(), "controller: {}", stderr(&c));
    let report = hosts.report();
    // PASS (exit 0), or FAIL (exit 1) when a loaded machine kept even the recorder from
    // keeping up; never anything else, and the exit code says what the report says.
    let expected = if report["verdict"] == "PASS" { 0 } else { 1 };
    assert!(
        report["verdict"] == "PASS" || report["verdict"] == "FAIL",
        "{report}"
    );
    assert_eq!(
        p.status.code(),
        Some(expected),
        "plant: {}\n{report}",
        stderr(&p)
    );
    assert_eq!(report["ticks"], 3001);
    assert_eq!(report["invalid_torques"], 0);
    let answered = report["answered"].as_u64().unwrap();
    assert!(answered > 1500, "most ticks are answered: {report}");
    let round_trip = latency(&report, "round_trip");
    let remote = latency(&report, "bridge_remote");
    let local = latency(&report, "bridge_local_hops");
    assert_eq!(remote["count"], round_trip["count"]);
    assert_eq!(local["count"], round_trip["count"]);
    let p50 = |row: &Value| row["p50_us"].as_f64().unwrap();
    assert!(p50(remote) > 0.0 && p50(local) > 0.0);
    assert!(
        p50(remote) <= p50(round_trip) && p50(local) <= p50(round_trip),
        "each part is below the whole: {report}"
    );
    assert!(
        std::fs::read_to_string(hosts.out.join("run/bridge_remote.hgrm")).is_ok(),
        "the split is written as histograms too"
    );
    // Zenoh's low-latency transport (TCP links): each outgoing pump sends its samples on the
    // socket itself; on the standard transport each sample wakes Zenoh's tx thread instead.
    for bridge in [&bridges.plant, &bridges.controller] {
        let tx_wakeups = thread_wakeups(bridge.id(), "tx-");
        assert!(
            tx_wakeups < answered / 4,
            "Zenoh's tx threads slept and woke {tx_wakeups} times for {answered} samples"
        );
    }
    let (plant_side, controller_side) = bridges.stop();
    for (threads, text) in threads.iter().zip([plant_side, controller_side]) {
        assert_housekeeping_below_the_samples(threads, &text);
        assert!(text.contains("(low-latency transport)"), "{text}");
    }
}

/// /proc/PID/task/TID/`file` of every thread of process `pid` (a thread that ended meanwhile
/// is left out).
fn task_files(pid: u32, file: &str) -> impl Iterator<Item = String> + '_ {
    let tasks = std::fs::read_dir(format!("/proc/{pid}/task")).unwrap();
    tasks
        .flatten()
        .filter_map(move |task| std::fs::read_to_string(task.path().join(file)).ok())
}

/// How often the threads of process `pid` whose names begin with `prefix` went to sleep
/// (`voluntary_ctxt_switches` of /proc/PID/task/TID/status, summed).
fn thread_wakeups(pid: u32, prefix: &str) -> u64 {
    let statuses: Vec<String> = task_files(pid, "status")
        .filter(|status| {
            status.lines().any(|l| {
                l.strip_prefix("Name:")
                    .is_some_and(|n| n.trim().starts_with(prefix))
            })
        })
        .collect();
    assert!(!statuses.is_empty(), "no thread {prefix}* in process {pid}");
    statuses
        .iter()
        .flat_map(|status| status.lines())
        .filter_map(|l| l.strip_prefix("voluntary_ctxt_switches:"))
        .map(|n| n.trim().parse::<u64>().unwrap())
        .sum()
}

/// (name, scheduling policy, real-time priority) of every thread of process `pid`, from
/// /proc/PID/task/TID/stat (fields 40 and 41, after the name in parentheses).
fn thread_policies(pid: u32) -> Vec<(String, u32, u32)> {
    task_files(pid, "stat")
        .map(|stat| {
            let (head, tail) = stat.rsplit_once(')').unwrap();
            let name = head.split_once('(').unwrap().1.to_string();
            let fields: Vec<&str> = tail.split_whitespace().collect();
            // `tail` starts at field 3 (the state).
            let field = |n: usize| fields[n - 3].parse::<u32>().unwrap();
            (name, field(41), field(40))
        })
        .collect()
}

/// A bridge's housekeeping threads, its presence thread (the node-list scans) and the
/// process's futex alarm thread (armhil::transport's long waits), run under SCHED_OTHER, and,
/// when the bridge could take real-time scheduling (its stderr has no warning), its outgoing
/// pump (`states-out` or `torques-out`) under SCHED_FIFO 61 and every other thread (Zenoh's,
/// the main thread) under SCHED_FIFO 60.
fn assert_housekeeping_below_the_samples(threads: &[(String, u32, u32)], stderr: &str) {
    const HOUSEKEEPING: [&str; 2] = ["presence", "armhil-alarm"];
    for name in HOUSEKEEPING {
        let found: Vec<_> = threads.iter().filter(|t| t.0 == name).collect();
        assert_eq!(found.len(), 1, "one {name} thread: {threads:?}");
        assert_eq!(found[0].1, libc::SCHED_OTHER as u32, "{threads:?}");
    }
    if !stderr.contains("cannot set SCHED_FIFO") {
        let is_pump = |name: &str| name == "states-out" || name == "torques-out";
        let pumps = threads.iter().filter(|t| is_pump(&t.0)).count();
        assert_eq!(pumps, 1, "one outgoing pump: {threads:?}");
        for thread in threads
            .iter()
            .filter(|t| !HOUSEKEEPING.contains(&t.0.as_str()))
        {
            let priority = if is_pump(&thread.0) { 61 } else { 60 };
            let fifo = (libc::SCHED_FIFO as u32, priority);
            assert_eq!((thread.1, thread.2), fifo, "{thread:?} of {threads:?}");
        }
        assert!(
            threads.len() > 3,
            "the pumps and Zenoh's threads: {threads:?}"
        );
    }
}

/// A scenario file: the default one with the controller's patience for a silent plant raised,
/// so that it waits out a bridge's restart.
fn patient_scenario(hosts: &Hosts) -> PathBuf {
    let path = hosts.out.join("patient.toml");
    let text = format!(
        "{}\n[hil]\nplant_timeout_ms = 20000\n",
        armhil::scenario::DEFAULT_SCENARIO_TOML
    );
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn killing_the_plant_side_bridge_faults_the_plant_and_a_new_one_resumes_the_run() {
    let hosts = Hosts::new("kill");
    let scenario = patient_scenario(&hosts);
    let scenario = scenario.to_str().unwrap();
    let mut bridges = hosts.bridges();
    let plant = hosts.plant(&[
        scenario,
        "--duration",
        "10",
        "--require",
        "0",
        "--deadline-us",
        WHOLE_PERIOD_DEADLINE_US,
    ]);
    let controller = hosts.controller(&[scenario, "--duration", "10"]);
    std::thread::sleep(Duration::from_secs(3));
    bridges.plant.kill().unwrap(); // SIGKILL: no cleanup, its shared memory stays behind
    let _ = bridges.plant.wait();
    std::thread::sleep(Duration::from_millis(800));
    bridges.plant = hosts.plant_bridge();
    let c = finish(controller, LIMIT);
    let p = finish(plant, LIMIT);
    assert!(c.status.success(), "controller: {}", stderr(&c));
    let report = hosts.report();
    assert!(report["faults_entered"].as_u64().unwrap() >= 1, "{report}");
    assert!(report["faulted_ticks"].as_u64().unwrap() >= 100, "{report}");
    assert!(report["resumed"].as_u64().unwrap() >= 1, "{report}");
    let plant_err = stderr(&p);
    assert!(plant_err.contains("resuming"), "{plant_err}");
    assert_eq!(report["ticks"], 10001);
    // Answers before the kill and after the restart: well over the 3 s before it.
    assert!(report["answered"].as_u64().unwrap() > 5000, "{report}");
    bridges.stop();
}

/// Liveness crosses: a lockstep plant whose remote controller is killed ends its run
/// (`lockstep_controller_gone`) instead of waiting for ever, and a controller whose remote
/// plant is killed exits.
#[test]
fn the_death_of_either_peer_is_seen_on_the_other_host() {
    let hosts = Hosts::new("liveness");
    let bridges = hosts.bridges();
    let plant = hosts.plant(&["--mode", "lockstep", "--duration", "600"]);
    let mut controller = hosts.controller(&["--mode", "lockstep", "--duration", "600"]);
    std::thread::sleep(Duration::from_secs(2));
    controller.kill().unwrap();
    let _ = controller.wait();
    let p = finish(plant, LIMIT);
    assert_eq!(p.status.code(), Some(1), "plant: {}", stderr(&p));
    assert_eq!(hosts.report()["stop_reason"], "lockstep_controller_gone");

    let mut plant = hosts.plant_at("second", &["--duration", "600", "--require", "0"]);
    let controller = hosts.controller(&["--duration", "600"]);
    std::thread::sleep(Duration::from_secs(2));
    plant.kill().unwrap();
    let _ = plant.wait();
    let c = finish(controller, LIMIT);
    let text = stderr(&c);
    assert!(
        !c.status.success(),
        "the controller reports its plant's death: {text}"
    );
    assert!(text.contains("died"), "{text}");
    bridges.stop();
}

/// A peer that drops its node and lives on (a C or Python client that closed its connection
/// and goes on with other work) is seen gone on the other host: its running process stands
/// for its node only until the bridge's next scan of the node list, a second at most.
#[test]
fn a_peer_that_closes_and_lives_on_is_seen_gone_on_the_other_host() {
    use armhil::transport::{hold_presence, peer_state, PeerState};
    let hosts = Hosts::new("closes");
    let bridges = hosts.bridges();
    let name = armhil::wire::controller_node_name(&hosts.prefix);
    let mirrored_as = |want: PeerState| {
        let began = Instant::now();
        while peer_state(&hosts.plant_domain, &name) != want {
            assert!(
                began.elapsed() < Duration::from_secs(20),
                "{name} is not {want:?} on the plant's host after 20 s"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
        began.elapsed()
    };
    // This test process is the controller's host's peer: it holds the controller's node.
    let node = hold_presence(&hosts.controller_domain, &name).unwrap();
    mirrored_as(PeerState::Alive);
    drop(node);
    let seen_gone = mirrored_as(PeerState::Absent);
    eprintln!("the closed peer was seen gone after {seen_gone:?}");
    bridges.stop();
}

/// A v1 torque sample: 6 joints, 80 bytes, the old type name.
#[repr(C)]
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("armhil.TorqueSample.v1")]
struct TorqueSampleV1 {
    abi_version: u32,
    flags: u32,
    seq: u64,
    publish_time_ns: u64,
    compute_time_ns: u64,
    tau: [f64; 6],
}

/// On the controller's host the bridge holds the prefix's services as the plant would: a peer
/// of the old wire is refused there, and a torque that claims another ABI in the v2 layout
/// crosses but is counted invalid by the plant, never applied.
#[test]
fn a_peer_of_another_wire_version_is_refused_across_the_bridge() {
    let hosts = Hosts::new("abi");
    let bridges = hosts.bridges();
    let plant = hosts.plant(&["--duration", "2", "--require", "0"]);

    let config = armhil::transport::domain_config(&hosts.controller_domain).unwrap();
    let node = NodeBuilder::new()
        .config(&config)
        .create::<ipc::Service>()
        .unwrap();
    let service = ServiceName::new(&format!("armhil/{}/torque", hosts.prefix)).unwrap();
    let started = Instant::now();
    let refusal = loop {
        match node
            .service_builder(&service)
            .publish_subscribe::<TorqueSampleV1>()
            .subscriber_max_buffer_size(4)
            .history_size(0)
            .max_publishers(1)
            .max_subscribers(4)
            .max_nodes(8)
            .open()
        {
            Err(e) if format!("{e:?}").contains("DoesNotExist") => {
                assert!(
                    started.elapsed() < LIMIT,
                    "the bridge never created the service"
                );
                std::thread::sleep(Duration::from_millis(20));
            }
            other => break other,
        }
    };
    let refusal = match refusal {
        Ok(_) => panic!("a v1 peer must be refused"),
        Err(e) => format!("{e:?}"),
    };
    assert!(refusal.contains("IncompatibleTypes"), "{refusal}");
    drop(node);

    let endpoint = armhil::transport::ControllerEndpoint::open(
        &hosts.controller_domain,
        &hosts.prefix,
        0,
        None,
    )
    .unwrap();
    let mut answered = 0;
    loop {
        let wait = endpoint.wait_state(
            None,
            armhil::timing::monotonic_ns() + 5_000_000_000,
            armhil::transport::Waiting::Sleep,
        );
        let Some((state, _)) = wait.sample else {
            break;
        };
        let mut torque = armhil::wire::TorqueSample::answer(state.seq, &[0.0; 6], 0);
        torque.abi_version = 1;
        endpoint.publish_torque(torque).unwrap();
        answered += 1;
        if state.flags & armhil::wire::plant_flags::STOPPING != 0 {
            break;
        }
    }
    drop(endpoint);
    let p = finish(plant, LIMIT);
    assert!(
        answered > 100,
        "the controller got states across: {answered}"
    );
    let report = hosts.report();
    assert_eq!(p.status.code(), Some(1), "{}", stderr(&p));
    assert_eq!(report["verdict"], "FAIL");
    assert_eq!(report["answered"], 0, "{report}");
    assert!(
        report["invalid_torques"].as_u64().unwrap() > 100,
        "{report}"
    );
    bridges.stop();
}

#[test]
fn bad_arguments_are_named() {
    let run = |args: &[&str]| {
        let out = Command::new(bin("armhil-bridge"))
            .args(args)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        stderr(&out)
    };
    let text = run(&["--side", "plant", "--prefix", "p1"]);
    assert!(text.contains("--listen or --connect"), "{text}");
    let text = run(&["--side", "plant", "--connect", "127.0.0.1:7447"]);
    assert!(
        text.contains("\"127.0.0.1:7447\"") && text.contains("tcp/HOST:PORT"),
        "{text}"
    );
    let text = run(&[
        "--side",
        "plant",
        "--prefix",
        "a/b",
        "--listen",
        "tcp/127.0.0.1:1",
    ]);
    assert!(text.contains("--prefix"), "{text}");
    let text = run(&["--side", "robot", "--listen", "tcp/127.0.0.1:1"]);
    assert!(text.contains("robot"), "{text}");
}
