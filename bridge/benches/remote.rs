//! The controller on another host, measured: armhil through two bridges beside raw Zenoh
//! ping-pongs (on the bridges' low-latency transport, and on Zenoh's standard one) and a raw
//! UDP ping-pong (the floor) over the same link, in the same run. Nothing here asserts a time.
//!
//! `cargo bench -p armhil-bridge --bench remote` measures over loopback (about 15 minutes;
//! `-- --direct-only --rounds 5 --seconds 5` about 3). `... -- --netns` (root, iproute2) puts
//! each side in a network namespace of its own, joined by a veth pair, and repeats the three
//! for each link below; only addresses inside those namespaces are used, and the namespaces go
//! when the bench ends (also on Ctrl-C or a failure). Delay, jitter and loss come from the
//! bench's own link emulator on the controller's side (`link_emulator`, each way), not from
//! `tc netem`: this machine's kernel has no `sch_netem`. `--seconds S` sets the
//! length of each measurement (default 10), `--rounds R` how often each is repeated (default 3,
//! alternating; the table gives medians), `--direct-only` measures the direct link alone. The markdown table is printed and written to
//! `target/bench-report/remote.md`.
//!
//! Each ping-pong is paced at 1 kHz (296-byte ping, 168-byte answer: a state and a torque),
//! the pinger on CPU 0 and the echo on CPU 1 under SCHED_FIFO 60; the whole bench holds
//! /dev/cpu_dma_latency at 0. The armhil row is a realtime `armhil-plant` (default scenario,
//! deadline 500 µs, its default RT settings) and `armhil-controller` with a bridge beside
//! each; the bridges' CPU use is read from /proc over the run.
//!
//! Internal: the same binary re-runs itself as each side (`--role ...`).

/// The tests' domain cleanup (it removes a domain this program owns).
#[path = "../../tests/common/domain.rs"]
mod domain;
#[path = "../../benches/common/help.rs"]
mod help;
#[path = "../src/link.rs"]
#[allow(dead_code, unused_imports)]
// the bridge's items this bench does not use, and its unit tests
mod link;
#[path = "../../benches/common/order.rs"]
mod order;

use std::net::UdpSocket;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::time::{Duration, Instant};

use armhil::timing::{monotonic_ns, sleep_until_ns, RtOptions};
use hdrhistogram::Histogram;
use serde_json::{json, Value};
use zenoh::Wait;

const PING_BYTES: usize = 296;
const PONG_BYTES: usize = 168;
const PERIOD_NS: u64 = 1_000_000;
const WARMUP: u64 = 300;

/// A link to measure over: direct, or through the link emulator (each way: delay ± jitter,
/// µs, and loss in parts per million).
struct Link {
    name: &'static str,
    emulated: Option<(u64, u64, u64)>,
}

const LINKS: [Link; 6] = [
    Link {
        name: "direct",
        emulated: None,
    },
    Link {
        name: "emulator, no delay",
        emulated: Some((0, 0, 0)),
    },
    Link {
        name: "emulator, 100 us +- 20 us each way",
        emulated: Some((100, 20, 0)),
    },
    Link {
        name: "emulator, 300 us +- 50 us each way",
        emulated: Some((300, 50, 0)),
    },
    Link {
        name: "emulator, 1 ms each way",
        emulated: Some((1000, 0, 0)),
    },
    Link {
        name: "emulator, 0.1 % loss each way",
        emulated: Some((0, 0, 1000)),
    },
];

/// What `--help` prints.
const USAGE: &str = "\
The controller on another host, measured: armhil through two bridges beside raw Zenoh
ping-pongs and a raw UDP ping-pong (the floor) over the same link, in the same run, paced at
1 kHz. Writes target/bench-report/remote.md. The realtime settings need root.

Usage: cargo build --release --workspace && cargo bench -p armhil-bridge --bench remote [-- OPTIONS]

Options:
  --seconds S     length of each measurement (default 10)
  --rounds R      how often each is repeated, alternating (default 3; the table gives medians)
  --direct-only   the direct link alone (no link emulator)
  --netns         each side in a network namespace of its own, joined by a veth pair (root,
                  iproute2); the emulated links' delay and loss come from the bench's own
                  link emulator
  -h, --help      this text
";

fn main() {
    help::exit_if_asked(USAGE);
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let Some(i) = args.iter().position(|a| a == "--role") {
        role(&args[i + 1..]);
        return;
    }
    let seconds: u64 = args
        .iter()
        .position(|a| a == "--seconds")
        .map(|i| args[i + 1].parse().expect("--seconds N"))
        .unwrap_or(10);
    let rounds: usize = args
        .iter()
        .position(|a| a == "--rounds")
        .map(|i| args[i + 1].parse().expect("--rounds N"))
        .unwrap_or(3);
    let netns = args.iter().any(|a| a == "--netns");
    let links = if args.iter().any(|a| a == "--direct-only") {
        &LINKS[..1]
    } else {
        &LINKS[..]
    };
    // Ctrl-C ends the measurement in progress, then the table is made of what was measured
    // (and the namespaces, with --netns, are removed).
    armhil::timing::install_stop_handler();
    let _pm_qos = armhil::timing::apply_rt(&RtOptions {
        cpu_dma_latency_zero: true,
        ..RtOptions::default()
    });
    let hosts = netns.then(Namespaces::create);
    let sides = hosts
        .as_ref()
        .map_or_else(Sides::loopback, Namespaces::sides);
    let mut rows = Vec::new();
    let mut rounds_measured = rounds;
    for (i, link) in links.iter().enumerate() {
        if armhil::timing::stop_requested() {
            break;
        }
        let (link_rows, link_rounds) = measure(link, &sides, seconds, rounds, i == 0);
        rows.extend(link_rows);
        rounds_measured = rounds_measured.min(link_rounds);
    }
    if rows.is_empty() {
        eprintln!("remote bench: stopped before a round was complete: nothing to report");
    } else {
        let table = markdown(&rows, seconds, rounds_measured);
        println!("{table}");
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/bench-report");
        let _ = std::fs::create_dir_all(&dir);
        let _ = std::fs::write(dir.join("remote.md"), &table);
    }
    drop(hosts); // the namespaces go before the exit
    if armhil::timing::stop_requested() {
        std::process::exit(130);
    }
}

/// Where each side runs: a command prefix (`ip netns exec NS`) and its address.
struct Sides {
    plant_prefix: Vec<String>,
    controller_prefix: Vec<String>,
    controller_addr: String,
}

impl Sides {
    fn loopback() -> Self {
        Sides {
            plant_prefix: Vec::new(),
            controller_prefix: Vec::new(),
            controller_addr: "127.0.0.1".into(),
        }
    }
}

/// Two network namespaces joined by a veth pair, removed on drop.
struct Namespaces {
    plant: String,
    controller: String,
}

fn ip(args: &[&str]) {
    let status = Command::new("ip").args(args).status().expect("run ip");
    assert!(status.success(), "ip {args:?} failed");
}

impl Namespaces {
    const PLANT_ADDR: &'static str = "10.231.0.1";
    const CONTROLLER_ADDR: &'static str = "10.231.0.2";

    fn create() -> Self {
        let id = std::process::id();
        let hosts = Namespaces {
            plant: format!("armhil-p{id}"),
            controller: format!("armhil-c{id}"),
        };
        ip(&["netns", "add", &hosts.plant]);
        ip(&["netns", "add", &hosts.controller]);
        ip(&[
            "link",
            "add",
            "ahveth-p",
            "netns",
            &hosts.plant,
            "type",
            "veth",
            "peer",
            "name",
            "ahveth-c",
            "netns",
            &hosts.controller,
        ]);
        for (ns, dev, addr) in [
            (&hosts.plant, "ahveth-p", Self::PLANT_ADDR),
            (&hosts.controller, "ahveth-c", Self::CONTROLLER_ADDR),
        ] {
            ip(&["-n", ns, "addr", "add", &format!("{addr}/24"), "dev", dev]);
            ip(&["-n", ns, "link", "set", dev, "up"]);
            ip(&["-n", ns, "link", "set", "lo", "up"]);
        }
        hosts
    }

    fn sides(&self) -> Sides {
        let exec = |ns: &str| vec!["ip".into(), "netns".into(), "exec".into(), ns.to_string()];
        Sides {
            plant_prefix: exec(&self.plant),
            controller_prefix: exec(&self.controller),
            controller_addr: Self::CONTROLLER_ADDR.into(),
        }
    }
}

impl Drop for Namespaces {
    fn drop(&mut self) {
        for ns in [&self.plant, &self.controller] {
            let _ = Command::new("ip").args(["netns", "del", ns]).status();
        }
    }
}

/// `program args` run under `prefix` (a namespace, or nothing).
fn command(prefix: &[String], program: &Path, args: &[String]) -> Command {
    let mut cmd = if prefix.is_empty() {
        Command::new(program)
    } else {
        let mut c = Command::new(&prefix[0]);
        c.args(&prefix[1..]).arg(program);
        c
    };
    cmd.args(args);
    cmd
}

fn me() -> PathBuf {
    std::env::current_exe().unwrap()
}

fn sibling(name: &str) -> PathBuf {
    Path::new(env!("CARGO_BIN_EXE_armhil-bridge"))
        .parent()
        .unwrap()
        .join(name)
}

fn strings(items: &[&str]) -> Vec<String> {
    items.iter().map(|s| s.to_string()).collect()
}

/// One link's row.
struct Row {
    link: String,
    udp: Value,
    /// Raw Zenoh on the bridges' transport (low-latency).
    zenoh: Value,
    /// Raw Zenoh on Zenoh's standard transport (its default).
    zenoh_standard: Value,
    armhil: Value,
}

/// The endpoints of one link's three measurements: where each server listens, and where
/// its client sends (the same, or the link emulator in front of it).
struct Ports {
    udp_server: String,
    udp_client: String,
    zenoh_server: String,
    zenoh_client: String,
    bridge_server: String,
    bridge_client: String,
}

impl Ports {
    fn new(addr: &str, emulated: bool) -> Self {
        let (proto, shift) = if emulated { ("udp", 10) } else { ("tcp", 0) };
        Ports {
            udp_server: format!("{addr}:17600"),
            udp_client: format!("{addr}:{}", 17600 + shift),
            zenoh_server: format!("{proto}/{addr}:17601"),
            zenoh_client: format!("{proto}/{addr}:{}", 17601 + shift),
            bridge_server: format!("{proto}/{addr}:17602"),
            bridge_client: format!("{proto}/{addr}:{}", 17602 + shift),
        }
    }
}

/// The rows of one link: the floors, armhil with the bridges on their peers' cores (the
/// default), and with `placements`, armhil with the bridges unpinned too (same floors); and
/// how many rounds went into them (fewer than `rounds` after Ctrl-C, none: no rows).
fn measure(
    link: &Link,
    sides: &Sides,
    seconds: u64,
    rounds: usize,
    placements: bool,
) -> (Vec<Row>, usize) {
    let name = link.name;
    let ports = Ports::new(&sides.controller_addr, link.emulated.is_some());
    let _emulator = link.emulated.map(|(delay, jitter, loss)| {
        let mut args = strings(&["--role", "link-emulator"]);
        args.extend([delay, jitter, loss].map(|v| v.to_string()));
        for port in [17600, 17601, 17602] {
            let addr = &sides.controller_addr;
            args.extend([format!("{addr}:{}", port + 10), format!("{addr}:{port}")]);
        }
        let child = command(&sides.controller_prefix, &me(), &args)
            .spawn()
            .expect("start the link emulator");
        std::thread::sleep(Duration::from_millis(200));
        KilledOnDrop(child)
    });
    let count = (seconds * 1000).to_string();
    let deadline = deadline_us(link);
    let bridges_transport =
        link::Transport::for_endpoints(&zenoh_endpoints(false, &ports.bridge_client));
    let (mut udp, mut pinned, mut unpinned) = (vec![], vec![], vec![]);
    let (mut zenoh, mut zenoh_standard) = (vec![], vec![]);
    // Rounds alternate the measurements, so that a slow spell of the shared host falls on
    // all of them; each number is the median over the rounds.
    for round in 1..=rounds {
        eprintln!(
            "remote bench: {name}: round {round}/{rounds}: UDP, Zenoh (two transports), armhil ({seconds} s each)"
        );
        udp.push(ping_pong(
            sides,
            &strings(&["--role", "udp-echo", &ports.udp_server]),
            &strings(&["--role", "udp-ping", &ports.udp_client, &count]),
        ));
        let zenoh_ping_pong = |transport: link::Transport| {
            let transport = transport.name();
            ping_pong(
                sides,
                &strings(&["--role", "zenoh-echo", &ports.zenoh_server, transport]),
                &strings(&[
                    "--role",
                    "zenoh-ping",
                    &ports.zenoh_client,
                    &count,
                    transport,
                ]),
            )
        };
        zenoh.push(zenoh_ping_pong(bridges_transport));
        zenoh_standard.push(if bridges_transport == link::Transport::Standard {
            zenoh.last().unwrap().clone()
        } else {
            zenoh_ping_pong(link::Transport::Standard)
        });
        pinned.push(through_bridges(sides, &ports, seconds, true, deadline));
        if placements {
            unpinned.push(through_bridges(sides, &ports, seconds, false, deadline));
        }
        // Ctrl-C cut this round short: the rounds before it make the table.
        if armhil::timing::stop_requested() {
            for runs in [
                &mut udp,
                &mut zenoh,
                &mut zenoh_standard,
                &mut pinned,
                &mut unpinned,
            ] {
                runs.truncate(round - 1);
            }
            eprintln!(
                "remote bench: stopped: {name} has {} of {rounds} rounds",
                round - 1
            );
            break;
        }
    }
    if pinned.is_empty() {
        return (Vec::new(), 0);
    }
    let row = |link: String, armhil: &[Value]| Row {
        link,
        udp: median(&udp),
        zenoh: median(&zenoh),
        zenoh_standard: median(&zenoh_standard),
        armhil: median(armhil),
    };
    let mut rows = vec![row(name.to_string(), &pinned)];
    if placements {
        rows.push(row(format!("{name}, bridges unpinned"), &unpinned));
    }
    (rows, pinned.len())
}

/// The bench's two iceoryx2 domains, removed when a measurement ends, also when it panics.
struct RemovedOnDrop([String; 2]);

impl Drop for RemovedOnDrop {
    fn drop(&mut self) {
        for domain in &self.0 {
            armhil::transport::cleanup_dead_nodes(domain);
            domain::remove_domain(domain);
        }
    }
}

/// A child process that ends with its owner, also when a measurement panics.
struct KilledOnDrop(Child);

impl Drop for KilledOnDrop {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The median of each number over `runs` (objects field by field; anything else from the
/// first run).
fn median(runs: &[Value]) -> Value {
    match &runs[0] {
        Value::Object(first) => Value::Object(
            first
                .keys()
                .map(|k| {
                    let field: Vec<Value> = runs.iter().map(|r| r[k].clone()).collect();
                    (k.clone(), median(&field))
                })
                .collect(),
        ),
        Value::Number(_) => {
            let xs: Vec<f64> = runs.iter().filter_map(Value::as_f64).collect();
            json!(order::median_range(&xs).0)
        }
        other => other.clone(),
    }
}

/// Starts the echo on the controller's side, runs the pinger on the plant's, returns its JSON.
fn ping_pong(sides: &Sides, echo: &[String], ping: &[String]) -> Value {
    if armhil::timing::stop_requested() {
        return Value::Null; // after Ctrl-C the round is dropped: measure nothing more
    }
    let mut echo = command(&sides.controller_prefix, &me(), echo)
        .spawn()
        .expect("start the echo");
    std::thread::sleep(Duration::from_millis(300));
    let out = command(&sides.plant_prefix, &me(), ping)
        .stderr(Stdio::inherit())
        .output()
        .expect("run the pinger");
    let _ = echo.kill();
    let _ = echo.wait();
    if armhil::timing::stop_requested() {
        return Value::Null; // Ctrl-C reached the pinger too; the round is dropped
    }
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "pinger output: {e}: {}",
            String::from_utf8_lossy(&out.stdout)
        )
    })
}

/// CPU seconds (user + system, all threads) of a process so far.
fn cpu_seconds(pid: u32) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    let after_name = stat.rsplit_once(')').map_or("", |(_, rest)| rest);
    let fields: Vec<&str> = after_name.split_whitespace().collect();
    let ticks = |i: usize| {
        fields
            .get(i)
            .and_then(|f| f.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    // After the name: state is field 3 of stat, so utime (14) and stime (15) are at 11, 12.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) } as f64;
    (ticks(11) + ticks(12)) / hz
}

/// The pid of the process `child` runs (itself, or the one `ip netns exec` became: it execs).
fn pid_of(child: &Child) -> u32 {
    child.id()
}

/// The deadline a user would give a link: 500 µs (the default) plus the link's worst round
/// trip (twice delay + 2 jitter), at most the 1 ms period (the plant's limit).
fn deadline_us(link: &Link) -> u64 {
    let (delay, jitter, _) = link.emulated.unwrap_or((0, 0, 0));
    (500 + 2 * (delay + 2 * jitter)).min(1000)
}

fn through_bridges(
    sides: &Sides,
    ports: &Ports,
    seconds: u64,
    pinned: bool,
    deadline_us: u64,
) -> Value {
    if armhil::timing::stop_requested() {
        return Value::Null; // after Ctrl-C the round is dropped: measure nothing more
    }
    let id = std::process::id();
    let out = std::env::temp_dir().join(format!("armhil-remote-bench-{id}"));
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(&out).unwrap();
    let (plant_domain, controller_domain) = (format!("arbp{id}_"), format!("arbc{id}_"));
    let _domains = RemovedOnDrop([plant_domain.clone(), controller_domain.clone()]);
    let prefix = format!("bench{id}");
    let bridge = |prefix_cmd: &[String], side: &str, domain: &str, how: &str, json: &Path| {
        let endpoint = if how == "--listen" {
            &ports.bridge_server
        } else {
            &ports.bridge_client
        };
        let mut args = strings(&[
            "--side",
            side,
            "--domain",
            domain,
            "--prefix",
            &prefix,
            how,
            endpoint,
            "--progress-s",
            "0",
            "--summary-json",
            json.to_str().unwrap(),
        ]);
        if !pinned {
            args.push("--no-pin".into());
        }
        command(prefix_cmd, &sibling("armhil-bridge"), &args)
            .stderr(Stdio::null())
            .spawn()
            .expect("start a bridge")
    };
    let plant_json = out.join("plant-bridge.json");
    let controller_json = out.join("controller-bridge.json");
    let bc = bridge(
        &sides.controller_prefix,
        "controller",
        &controller_domain,
        "--listen",
        &controller_json,
    );
    let bp = bridge(
        &sides.plant_prefix,
        "plant",
        &plant_domain,
        "--connect",
        &plant_json,
    );
    std::thread::sleep(Duration::from_millis(500));
    let duration = seconds.to_string();
    let controller = command(
        &sides.controller_prefix,
        &sibling("armhil-controller"),
        &strings(&[
            "--domain",
            &controller_domain,
            "--prefix",
            &prefix,
            "--duration",
            &duration,
        ]),
    )
    .stdout(Stdio::null())
    .stderr(Stdio::null())
    .spawn()
    .expect("start armhil-controller");
    let cpu_before = (cpu_seconds(pid_of(&bp)), cpu_seconds(pid_of(&bc)));
    let started = Instant::now();
    let run_dir = out.join("run");
    let plant = command(
        &sides.plant_prefix,
        &sibling("armhil-plant"),
        &strings(&[
            "--domain",
            &plant_domain,
            "--prefix",
            &prefix,
            "--duration",
            &duration,
            "--require",
            "0",
            "--deadline-us",
            &deadline_us.to_string(),
            "--out",
            run_dir.to_str().unwrap(),
        ]),
    )
    .stdout(Stdio::null())
    .stderr(Stdio::null())
    .status()
    .expect("run armhil-plant");
    let wall = started.elapsed().as_secs_f64();
    let cpu_after = (cpu_seconds(pid_of(&bp)), cpu_seconds(pid_of(&bc)));
    let mut controller = controller;
    let _ = controller.wait();
    for b in [&bp, &bc] {
        // SAFETY: signalling our own child.
        unsafe { libc::kill(b.id() as i32, libc::SIGINT) };
    }
    for mut b in [bp, bc] {
        let _ = b.wait();
    }
    let report: Value = match std::fs::read_to_string(run_dir.join("report.json"))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
    {
        Some(report) => report,
        None if armhil::timing::stop_requested() => return Value::Null, // the round is dropped
        None => panic!("armhil-plant wrote no report ({plant:?})"),
    };
    let plant_bridge: Value = std::fs::read_to_string(&plant_json)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or(Value::Null);
    let latency = |name: &str| {
        report["latency"]
            .as_array()
            .and_then(|rows| rows.iter().find(|r| r["name"] == name).cloned())
            .unwrap_or(Value::Null)
    };
    let _ = std::fs::remove_dir_all(&out);
    json!({
        "deadline_us": deadline_us,
        "compliance_percent": report["compliance_percent"],
        "round_trip": latency("round_trip"),
        "bridge_remote": latency("bridge_remote"),
        "bridge_local_hops": latency("bridge_local_hops"),
        "bridge_wait_all": plant_bridge["wait"],
        "cpu_percent_plant_bridge": 100.0 * (cpu_after.0 - cpu_before.0) / wall,
        "cpu_percent_controller_bridge": 100.0 * (cpu_after.1 - cpu_before.1) / wall,
    })
}

/// A percentile, µs, or "-" for a histogram without samples.
fn us(v: &Value, key: &str) -> String {
    match v[key].as_f64() {
        Some(x) if v["count"].as_f64() != Some(0.0) => format!("{x:.0}"),
        _ => "-".into(),
    }
}

/// "p50 / p99 / p99.9" of a ping-pong.
fn percentiles(v: &Value) -> String {
    format!(
        "{} / {} / {}",
        us(v, "p50_us"),
        us(v, "p99_us"),
        us(v, "p99_9_us")
    )
}

fn ratio(a: &Value, b: &Value, key: &str, compliance: f64) -> String {
    match (a[key].as_f64(), b[key].as_f64()) {
        (Some(x), Some(y)) if y > 0.0 && compliance >= 99.0 => format!("{:.2}", x / y),
        (Some(x), Some(y)) if y > 0.0 && compliance >= 90.0 => format!("{:.2}*", x / y),
        _ => "-".into(),
    }
}

fn markdown(rows: &[Row], seconds: u64, rounds: usize) -> String {
    let mut t = format!(
        "Paced 1 kHz round trips, µs (p50 / p99 / p99.9): the median of {rounds} rounds of {seconds} s, the measurements alternating. armhil: the plant's round trip of the answers in time (a ratio marked * leaves out the late answers of a run below 99 % compliance; none is given below 90 %); the bridge's wait counts every answer.\n\n\
         | link | UDP floor | raw Zenoh, low-latency transport (the bridges') | raw Zenoh, standard transport (Zenoh's default) | armhil via 2 bridges | deadline | compliance | of which bridge_remote | bridge wait, all answers (p50 / p99) | armhil / Zenoh low-latency (p50, p99) | armhil / Zenoh standard (p50, p99) | bridge CPU, plant / controller side |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n"
    );
    for r in rows {
        let rt = &r.armhil["round_trip"];
        let remote = &r.armhil["bridge_remote"];
        let all = &r.armhil["bridge_wait_all"];
        let compliance = r.armhil["compliance_percent"].as_f64().unwrap_or(f64::NAN);
        t += &format!(
            "| {} | {} | {} | {} | {} / {} / {} | {:.0} µs | {:.2} % | {} / {} | {} / {} | {}, {} | {}, {} | {:.1} % / {:.1} % |\n",
            r.link,
            percentiles(&r.udp),
            percentiles(&r.zenoh),
            percentiles(&r.zenoh_standard),
            us(rt, "p50_us"),
            us(rt, "p99_us"),
            us(rt, "p99_9_us"),
            r.armhil["deadline_us"].as_f64().unwrap_or(f64::NAN),
            compliance,
            us(remote, "p50_us"),
            us(remote, "p99_us"),
            us(all, "p50_us"),
            us(all, "p99_us"),
            ratio(rt, &r.zenoh, "p50_us", compliance),
            ratio(rt, &r.zenoh, "p99_us", compliance),
            ratio(rt, &r.zenoh_standard, "p50_us", compliance),
            ratio(rt, &r.zenoh_standard, "p99_us", compliance),
            r.armhil["cpu_percent_plant_bridge"].as_f64().unwrap_or(f64::NAN),
            r.armhil["cpu_percent_controller_bridge"]
                .as_f64()
                .unwrap_or(f64::NAN),
        );
    }
    t += "\nLost answers of the ping-pongs (no answer within 100 ms; median per round): ";
    let lost: Vec<String> = rows
        .iter()
        .map(|r| {
            let lost = |v: &Value| v["lost"].as_f64().unwrap_or(f64::NAN);
            format!(
                "{}: UDP {:.0}, Zenoh low-latency {:.0}, Zenoh standard {:.0}",
                r.link,
                lost(&r.udp),
                lost(&r.zenoh),
                lost(&r.zenoh_standard)
            )
        })
        .collect();
    t += &lost.join("; ");
    t + "\n"
}

// ---- the roles -------------------------------------------------------------------------

fn pin(cpu: usize) {
    let _ = armhil::timing::apply_rt(&RtOptions {
        cpu: Some(cpu),
        fifo_priority: Some(60),
        lock_memory: true,
        cpu_dma_latency_zero: false,
    });
}

fn role(args: &[String]) {
    match args[0].as_str() {
        "udp-echo" => udp_echo(&args[1]),
        "udp-ping" => print_json(udp_ping(&args[1], args[2].parse().unwrap())),
        "zenoh-echo" => zenoh_echo(&args[1], transport(&args[2])),
        "zenoh-ping" => print_json(zenoh_ping(
            &args[1],
            args[2].parse().unwrap(),
            transport(&args[3]),
        )),
        "link-emulator" => link_emulator(&args[1..]),
        other => panic!("unknown role {other}"),
    }
}

fn transport(name: &str) -> link::Transport {
    [link::Transport::LowLatency, link::Transport::Standard]
        .into_iter()
        .find(|t| t.name() == name)
        .unwrap_or_else(|| panic!("unknown Zenoh transport {name}"))
}

fn print_json(h: (Histogram<u64>, u64)) {
    let (h, lost) = h;
    let at = |q: f64| h.value_at_quantile(q) as f64 / 1e3;
    println!(
        "{}",
        json!({"count": h.len(), "lost": lost, "p50_us": at(0.5), "p99_us": at(0.99),
               "p99_9_us": at(0.999), "max_us": h.max() as f64 / 1e3})
    );
}

fn histogram() -> Histogram<u64> {
    Histogram::new_with_bounds(1, 60_000_000_000, 3).unwrap()
}

fn udp_echo(bind: &str) {
    pin(1);
    let socket = UdpSocket::bind(bind).expect("bind the UDP echo");
    let mut buf = [0u8; 2048];
    let mut answer = [0u8; PONG_BYTES];
    loop {
        let Ok((n, from)) = socket.recv_from(&mut buf) else {
            continue;
        };
        answer[..8].copy_from_slice(&buf[..8.min(n)]);
        let _ = socket.send_to(&answer, from);
    }
}

/// `count` paced pings after a warm-up; (round trips, lost).
fn paced<F: FnMut(u64) -> Option<u64>>(count: u64, mut one: F) -> (Histogram<u64>, u64) {
    pin(0);
    let mut h = histogram();
    let mut lost = 0;
    let mut next = monotonic_ns();
    for seq in 0..count + WARMUP {
        next += PERIOD_NS;
        sleep_until_ns(next, &|| false);
        match one(seq) {
            Some(rtt) if seq >= WARMUP => {
                let _ = h.record(rtt.max(1));
            }
            Some(_) => {}
            None if seq >= WARMUP => lost += 1,
            None => {}
        }
        let now = monotonic_ns();
        if now > next {
            next = now; // a lost answer's timeout: start again from now
        }
    }
    (h, lost)
}

fn udp_ping(target: &str, count: u64) -> (Histogram<u64>, u64) {
    let socket = UdpSocket::bind("0.0.0.0:0").unwrap();
    socket.connect(target).unwrap();
    socket
        .set_read_timeout(Some(Duration::from_millis(100)))
        .unwrap();
    let mut ping = [0u8; PING_BYTES];
    let mut buf = [0u8; 2048];
    paced(count, |seq| {
        ping[..8].copy_from_slice(&seq.to_le_bytes());
        let sent = monotonic_ns();
        socket.send(&ping).ok()?;
        loop {
            let n = socket.recv(&mut buf).ok()?;
            if n >= 8 && buf[..8] == seq.to_le_bytes() {
                return Some(monotonic_ns() - sent);
            }
        }
    })
}

fn zenoh_endpoints(listen: bool, endpoint: &str) -> link::Endpoints {
    let mut e = link::Endpoints::default();
    if listen {
        e.listen.push(endpoint.to_string());
    } else {
        e.connect.push(endpoint.to_string());
    }
    e
}

/// Answers each ping from Zenoh's own receive thread (a callback), as zenoh's z_pong does.
fn zenoh_echo(endpoint: &str, transport: link::Transport) {
    pin(1);
    let session = link::open(&zenoh_endpoints(true, endpoint), transport).unwrap();
    let publisher = Arc::new(link::sample_publisher(&session, "armhil-bench/pong").unwrap());
    let _subscriber = session
        .declare_subscriber("armhil-bench/ping")
        .callback(move |sample| {
            let mut answer = [0u8; PONG_BYTES];
            let bytes = sample.payload().to_bytes();
            answer[..8].copy_from_slice(&bytes[..8.min(bytes.len())]);
            let _ = publisher.put(answer.as_slice()).wait();
        })
        .wait()
        .unwrap();
    loop {
        std::thread::sleep(Duration::from_secs(1));
    }
}

fn zenoh_ping(endpoint: &str, count: u64, transport: link::Transport) -> (Histogram<u64>, u64) {
    pin(0);
    let session = link::open(&zenoh_endpoints(false, endpoint), transport).unwrap();
    let publisher = link::sample_publisher(&session, "armhil-bench/ping").unwrap();
    let answers = link::subscribe(&session, "armhil-bench/pong").unwrap();
    let started = Instant::now();
    while link::peer_count(&session) == 0 {
        assert!(started.elapsed() < Duration::from_secs(20), "no Zenoh echo");
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(200)); // the declarations cross
    let mut ping = [0u8; PING_BYTES];
    paced(count, |seq| {
        ping[..8].copy_from_slice(&seq.to_le_bytes());
        let sent = monotonic_ns();
        publisher.put(ping.as_slice()).wait().ok()?;
        loop {
            let answer = link::next(&answers, Duration::from_millis(100))?;
            let bytes = answer.payload().to_bytes();
            if bytes.len() >= 8 && bytes[..8] == seq.to_le_bytes() {
                return Some(monotonic_ns() - sent);
            }
        }
    })
}

/// A datagram waiting in the link emulator.
struct InFlight {
    due_ns: u64,
    order: u64,
    /// Which pair and direction: (pair index, towards the server).
    route: (usize, bool),
    bytes: Vec<u8>,
}

impl PartialEq for InFlight {
    fn eq(&self, other: &Self) -> bool {
        (self.due_ns, self.order) == (other.due_ns, other.order)
    }
}
impl Eq for InFlight {}
impl PartialOrd for InFlight {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for InFlight {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        // A min-heap on (due time, arrival order).
        (other.due_ns, other.order).cmp(&(self.due_ns, self.order))
    }
}

/// A userspace netem for UDP (this machine's kernel has no sch_netem): for each
/// `FRONT BACK` address pair it receives datagrams on FRONT and passes them to BACK, and the
/// answers back to their sender, each after `delay ± jitter` µs (uniform) unless dropped
/// with probability `loss` ppm. Jitter reorders, as netem's does. Runs until killed.
/// Args: DELAY_US JITTER_US LOSS_PPM (FRONT BACK)...
fn link_emulator(args: &[String]) {
    use std::os::fd::AsRawFd;
    let _ = armhil::timing::apply_rt(&RtOptions {
        fifo_priority: Some(65),
        lock_memory: true,
        ..RtOptions::default()
    });
    let number = |i: usize| args[i].parse::<u64>().expect("a number");
    let (delay_ns, jitter_ns, loss_ppm) = (number(0) * 1000, number(1) * 1000, number(2));
    // Per pair: the front socket, the back address, and the client behind the front (one
    // socket towards the back per pair: each measurement has a single client).
    let mut pairs = Vec::new();
    for pair in args[3..].chunks(2) {
        let front = UdpSocket::bind(&pair[0]).expect("bind the emulator's front");
        let back = UdpSocket::bind("0.0.0.0:0").unwrap();
        back.connect(&pair[1]).unwrap();
        front.set_nonblocking(true).unwrap();
        back.set_nonblocking(true).unwrap();
        pairs.push((front, back, None::<std::net::SocketAddr>));
    }
    let mut rng = armhil::rng::Rng::new(0x11ce);
    let mut heap = std::collections::BinaryHeap::<InFlight>::new();
    let mut order = 0;
    let mut buf = vec![0u8; 65536];
    loop {
        let now = monotonic_ns();
        while heap.peek().is_some_and(|p| p.due_ns <= now) {
            let p = heap.pop().unwrap();
            let (front, back, client) = &pairs[p.route.0];
            if p.route.1 {
                let _ = back.send(&p.bytes);
            } else if let Some(client) = client {
                let _ = front.send_to(&p.bytes, client);
            }
        }
        let mut fds: Vec<libc::pollfd> = pairs
            .iter()
            .flat_map(|(f, b, _)| [f.as_raw_fd(), b.as_raw_fd()])
            .map(|fd| libc::pollfd {
                fd,
                events: libc::POLLIN,
                revents: 0,
            })
            .collect();
        let wait = heap
            .peek()
            .map_or(100_000_000, |p| p.due_ns.saturating_sub(monotonic_ns()));
        let timeout = libc::timespec {
            tv_sec: (wait / 1_000_000_000) as libc::time_t,
            tv_nsec: (wait % 1_000_000_000) as libc::c_long,
        };
        // SAFETY: valid pollfds and timespec.
        unsafe { libc::ppoll(fds.as_mut_ptr(), fds.len() as _, &timeout, std::ptr::null()) };
        for (i, (front, back, client)) in pairs.iter_mut().enumerate() {
            let mut arrived = Vec::new();
            while let Ok((n, from)) = front.recv_from(&mut buf) {
                *client = Some(from);
                arrived.push((true, buf[..n].to_vec()));
            }
            while let Ok(n) = back.recv(&mut buf) {
                arrived.push((false, buf[..n].to_vec()));
            }
            for (towards_server, bytes) in arrived {
                if rng.unit() * 1e6 < loss_ppm as f64 {
                    continue;
                }
                let spread = rng.uniform(-(jitter_ns as f64), jitter_ns as f64);
                let due_ns = (monotonic_ns() as f64 + delay_ns as f64 + spread) as u64;
                order += 1;
                heap.push(InFlight {
                    due_ns,
                    order,
                    route: (i, towards_server),
                    bytes,
                });
            }
        }
    }
}
