//! armhil-bridge: carries one armhil prefix between the iceoryx2 domains of two machines over
//! Zenoh, so that a controller on another machine drives the plant unchanged.
//!
//! Run one on the plant's host (`--side plant`) and one on the controller's
//! (`--side controller`), one of them listening and the other connecting. The plant-side
//! bridge stands in for the controller (it subscribes to states and holds the prefix's torque
//! publisher), the controller-side bridge for the plant. docs/remote-controllers.md says what
//! crosses and how the deadlines are judged.

mod alloc_count;
mod link;
mod presence;
mod pump;
mod sides;
mod summary;

use std::process::ExitCode;
use std::time::{Duration, Instant};

use clap::{Parser, ValueEnum};

use armhil::timing::{install_stop_handler, stop_requested};
use armhil::transport;
use armhil::wire;

use link::{Endpoints, Keys};
use pump::Counters;
use summary::Summary;

#[global_allocator]
static ALLOCATOR: alloc_count::Counting = alloc_count::Counting;

/// Which host this bridge is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Side {
    /// The plant's host: states go out, torques come in.
    Plant,
    /// The controller's host: states come in, torques go out.
    Controller,
}

#[derive(Parser, Debug)]
#[command(
    name = "armhil-bridge",
    version,
    about = "Carries an armhil prefix (states, torques, their wake-ups, liveness) between the iceoryx2 domains of two machines over Zenoh",
    after_help = "Example, plant host 10.0.0.1 and controller host:\n  plant host:      armhil-bridge --side plant --prefix arm --listen tcp/10.0.0.1:7447\n  controller host: armhil-bridge --side controller --prefix arm --connect tcp/10.0.0.1:7447\nthen armhil-plant and the controller run as they do on one machine. Stop with Ctrl-C."
)]
struct Args {
    /// Which host this bridge runs on.
    #[arg(long, value_enum)]
    side: Side,
    /// The prefix to carry (armhil/<prefix>/...), the same on both hosts.
    #[arg(long, default_value = "default")]
    prefix: String,
    /// The local iceoryx2 domain (the one the plant, or the controller, uses here).
    #[arg(long, env = "ARMHIL_DOMAIN", default_value = transport::DEFAULT_DOMAIN)]
    domain: String,
    /// A Zenoh endpoint to listen on, e.g. tcp/0.0.0.0:7447 (repeatable). With TCP endpoints
    /// only, the bridges use Zenoh's low-latency transport; any udp/ endpoint keeps the
    /// standard one.
    #[arg(long, value_name = "ENDPOINT")]
    listen: Vec<String>,
    /// A Zenoh endpoint of the other bridge to connect to, e.g. tcp/10.0.0.1:7447
    /// (repeatable; retried until it answers, and again whenever the link drops).
    #[arg(long, value_name = "ENDPOINT")]
    connect: Vec<String>,
    /// SCHED_FIFO priority of the bridge's threads, Zenoh's included (they inherit it), when
    /// permitted; the two sample pumps run one above it (at most 99), so that a sample from
    /// the local peer never waits behind Zenoh's threads. Below the plant's (80) and the
    /// controller's (70) defaults. The presence thread (the node-list scans) runs under
    /// SCHED_OTHER.
    #[arg(long, default_value_t = 60, value_parser = clap::value_parser!(i32).range(1..=99))]
    rt_priority: i32,
    /// Pin the bridge (all its threads) to this CPU. Default: its peer's default core (0, the
    /// plant's, on the plant side; 1, the controller's, on the controller side): the peer
    /// sleeps while the bridge works, so they take turns without a cross-core wake-up.
    #[arg(long, value_name = "N")]
    cpu: Option<usize>,
    /// Leave the bridge unpinned (any core).
    #[arg(long, conflicts_with = "cpu")]
    no_pin: bool,
    /// No real-time settings (SCHED_OTHER, no memory locking).
    #[arg(long)]
    no_rt: bool,
    /// Seconds between progress lines (0: none).
    #[arg(long, default_value_t = 5.0)]
    progress_s: f64,
    /// Write the summary (counts, wait percentiles) to this JSON file at exit.
    #[arg(long, value_name = "PATH")]
    summary_json: Option<std::path::PathBuf>,
}

/// Exit codes: 0 stopped by a signal, 2 bad arguments or setup (the message says which).
fn main() -> ExitCode {
    let args = Args::parse();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("armhil-bridge: {message}");
            ExitCode::from(2)
        }
    }
}

fn check(args: &Args) -> Result<(), String> {
    wire::validate_prefix(&args.prefix).map_err(|e| format!("--prefix: {e}"))?;
    transport::domain_config(&args.domain)
        .map_err(|e| format!("--domain {:?}: {e}", args.domain))?;
    if args.listen.is_empty() && args.connect.is_empty() {
        return Err("give at least one --listen or --connect ENDPOINT (e.g. --listen tcp/0.0.0.0:7447 on one host, --connect tcp/HOST:7447 on the other)".into());
    }
    for endpoint in args.listen.iter().chain(&args.connect) {
        let ok = endpoint
            .split_once('/')
            .is_some_and(|(proto, addr)| matches!(proto, "tcp" | "udp") && addr.contains(':'));
        if !ok {
            return Err(format!("endpoint {endpoint:?}: write it as Zenoh does, tcp/HOST:PORT or udp/HOST:PORT (this build carries TCP and UDP)"));
        }
    }
    if !(args.progress_s >= 0.0 && args.progress_s.is_finite()) {
        return Err(format!(
            "--progress-s {}: must be 0 (none) or a positive number of seconds",
            args.progress_s
        ));
    }
    Ok(())
}

/// The real-time settings the options ask for (None with `--no-rt`).
fn rt_options(args: &Args) -> Option<armhil::timing::RtOptions> {
    (!args.no_rt).then_some(armhil::timing::RtOptions {
        cpu: match (args.no_pin, args.cpu, args.side) {
            (true, _, _) => None,
            (false, Some(cpu), _) => Some(cpu),
            (false, None, Side::Plant) => Some(0),
            (false, None, Side::Controller) => Some(1),
        },
        fifo_priority: Some(args.rt_priority),
        lock_memory: true,
        cpu_dma_latency_zero: false,
    })
}

fn run(args: &Args) -> Result<(), String> {
    check(args)?;
    install_stop_handler();
    // Before the session opens: Zenoh's runtime threads inherit the scheduling settings.
    let _rt = rt_options(args).map(|o| armhil::timing::apply_rt_or_warn("armhil-bridge", &o));
    let endpoints = Endpoints {
        listen: args.listen.clone(),
        connect: args.connect.clone(),
    };
    let transport = link::Transport::for_endpoints(&endpoints);
    let session = link::open(&endpoints, transport).map_err(|e| e.0)?;
    let keys = Keys::new(&args.prefix);
    let (domain, prefix) = (args.domain.as_str(), args.prefix.as_str());
    let place = sides::Place {
        session: &session,
        keys: &keys,
        domain,
        prefix,
    };
    let shared = sides::Shared::new();
    let (side, pumps, roles, presence_keys) = match args.side {
        Side::Plant => (
            "plant",
            sides::plant_side(&place, &shared)?,
            presence::Roles {
                domain: domain.to_string(),
                local_peer: wire::plant_node_name(prefix),
                far_peer: wire::controller_node_name(prefix),
            },
            (&keys.presence_of_plant, &keys.presence_of_controller),
        ),
        Side::Controller => (
            "controller",
            sides::controller_side(&place, &shared)?,
            presence::Roles {
                domain: domain.to_string(),
                local_peer: wire::controller_node_name(prefix),
                far_peer: wire::plant_node_name(prefix),
            },
            (&keys.presence_of_controller, &keys.presence_of_plant),
        ),
    };
    let presence_pub = link::sample_publisher(&session, presence_keys.0).map_err(|e| e.0)?;
    let presence_sub = link::subscribe(&session, presence_keys.1).map_err(|e| e.0)?;
    let presence = std::thread::Builder::new()
        .name("presence".into())
        .spawn(move || presence::run(&roles, &presence_pub, &presence_sub))
        .map_err(|e| format!("cannot start the presence thread: {e}"))?;
    eprintln!(
        "armhil-bridge: {side} side of prefix {prefix:?} in domain {domain:?}, Zenoh listen {:?} connect {:?} ({} transport); Ctrl-C stops",
        args.listen,
        args.connect,
        transport.name()
    );
    let started = Instant::now();
    let allocations_at_start = alloc_count::allocations();
    watch(args, &session, &shared);
    let allocations = alloc_count::allocations() - allocations_at_start;
    let _ = pumps.outgoing.join();
    let _ = presence.join();
    let summary = Summary::new(side, prefix, started.elapsed(), &shared, allocations);
    eprintln!("{}", summary.text());
    if let Some(path) = &args.summary_json {
        std::fs::write(path, summary.json() + "\n")
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    }
    let _ = session.close();
    Ok(())
}

/// Until a stop is requested: prints link changes at once and a progress line every
/// `--progress-s`.
fn watch(args: &Args, session: &zenoh::Session, shared: &sides::Shared) {
    let (out, inbound) = (&shared.out, &shared.inbound);
    let mut linked = None;
    let mut last_progress = Instant::now();
    while !stop_requested() {
        std::thread::sleep(Duration::from_millis(100));
        let peers = link::peer_count(session);
        if linked != Some(peers > 0) {
            let word = if peers > 0 {
                "up"
            } else {
                "down (waiting for the other bridge)"
            };
            eprintln!("armhil-bridge: link {word}");
            linked = Some(peers > 0);
        }
        if args.progress_s > 0.0 && last_progress.elapsed().as_secs_f64() >= args.progress_s {
            eprintln!(
                "armhil-bridge: out {} in {} (malformed {}, lost {})",
                Counters::get(&out.relayed),
                Counters::get(&inbound.relayed),
                Counters::get(&inbound.malformed),
                Counters::get(&out.lost) + Counters::get(&inbound.lost)
            );
            last_progress = Instant::now();
        }
    }
}
