//! armhil-bridge: carries one armhil prefix between the iceoryx2 domains of two machines over
//! Zenoh, so that a controller on another machine drives the plant unchanged.
//!
//! Run one on the plant's host (`--side plant`) and one on the controller's
//! (`--side controller`), one of them listening and the other connecting. The plant-side
//! bridge stands in for the controller (it subscribes to states and holds the prefix's torque
//! publisher), the controller-side bridge for the plant. docs/remote-controllers.md says what
//! crosses and how the deadlines are judged.

mod link;
mod presence;
mod pump;
mod summary;

use std::process::ExitCode;
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use clap::{Parser, ValueEnum};

use armhil::timing::{install_stop_handler, stop_requested};
use armhil::transport::{self, TransportSetupError};
use armhil::wire::{self, StateSample, TorqueSample};

use link::{Endpoints, Keys};
use pump::{Counters, StateTimes};
use summary::Summary;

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
    /// A Zenoh endpoint to listen on, e.g. tcp/0.0.0.0:7447 (repeatable).
    #[arg(long, value_name = "ENDPOINT")]
    listen: Vec<String>,
    /// A Zenoh endpoint of the other bridge to connect to, e.g. tcp/10.0.0.1:7447
    /// (repeatable; retried until it answers, and again whenever the link drops).
    #[arg(long, value_name = "ENDPOINT")]
    connect: Vec<String>,
    /// SCHED_FIFO priority of every bridge thread, Zenoh's included (they inherit it), when
    /// permitted; below the plant's (80) and the controller's (70) defaults.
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

/// Node names of this bridge's own ports (not the peers' names: those are mirrored).
fn node_name(prefix: &str, direction: &str) -> String {
    format!("armhil-bridge.{prefix}.{direction}")
}

/// Starts a thread that sets up its ports with `setup`, reports the result, then runs `body`.
fn spawn<P: 'static>(
    name: &str,
    ready: mpsc::Sender<Result<(), String>>,
    setup: impl FnOnce() -> Result<P, TransportSetupError> + Send + 'static,
    body: impl FnOnce(P) + Send + 'static,
) -> std::thread::JoinHandle<()> {
    std::thread::Builder::new()
        .name(name.to_string())
        .spawn(move || match setup() {
            Ok(ports) => {
                let _ = ready.send(Ok(()));
                body(ports);
            }
            Err(e) => {
                let _ = ready.send(Err(e.to_string()));
            }
        })
        .expect("spawn a bridge thread")
}

fn run(args: &Args) -> Result<(), String> {
    check(args)?;
    install_stop_handler();
    // Before the session opens: Zenoh's runtime threads inherit the scheduling settings.
    let _rt = (!args.no_rt).then(|| {
        armhil::timing::apply_rt_or_warn(
            "armhil-bridge",
            &armhil::timing::RtOptions {
                cpu: match (args.no_pin, args.cpu, args.side) {
                    (true, _, _) => None,
                    (false, Some(cpu), _) => Some(cpu),
                    (false, None, Side::Plant) => Some(0),
                    (false, None, Side::Controller) => Some(1),
                },
                fifo_priority: Some(args.rt_priority),
                lock_memory: true,
                cpu_dma_latency_zero: false,
            },
        )
    });
    let endpoints = Endpoints {
        listen: args.listen.clone(),
        connect: args.connect.clone(),
    };
    let session = link::open(&endpoints).map_err(|e| e.to_string())?;
    let keys = Keys::new(&args.prefix);
    let (out_key, in_key, presence_out, presence_in) = match args.side {
        Side::Plant => (
            &keys.state,
            &keys.torque,
            &keys.presence_of_plant,
            &keys.presence_of_controller,
        ),
        Side::Controller => (
            &keys.torque,
            &keys.state,
            &keys.presence_of_controller,
            &keys.presence_of_plant,
        ),
    };
    let link_error = |e: link::LinkError| e.to_string();
    let setup_error = |e: TransportSetupError| e.to_string();
    let sample_out = link::sample_publisher(&session, out_key).map_err(link_error)?;
    let presence_pub = link::sample_publisher(&session, presence_out).map_err(link_error)?;
    let presence_sub = link::subscribe(&session, presence_in).map_err(link_error)?;

    let out_counters = Arc::new(Counters::default());
    let in_counters = Arc::new(Counters::default());
    let times = Arc::new(StateTimes::default());
    let waits = Arc::new(Mutex::new(summary::histogram()));
    let (ready_tx, ready_rx) = mpsc::channel();
    let domain = args.domain.clone();
    let prefix = args.prefix.clone();
    let out_name = node_name(&prefix, "out");
    let in_name = node_name(&prefix, "in");
    let (d, p, c, t, w) = (
        domain.clone(),
        prefix.clone(),
        out_counters.clone(),
        times.clone(),
        waits.clone(),
    );
    // Zenoh -> local is a callback on Zenoh's thread; local -> Zenoh a thread of its own that
    // sleeps on the local peer's event.
    let (_incoming, outgoing) = match args.side {
        Side::Plant => {
            let outbound =
                transport::outbound_torques(&domain, &prefix, &in_name).map_err(setup_error)?;
            let (t_in, w_in) = (times.clone(), waits.clone());
            let incoming = pump::zenoh_to_local::<TorqueSample>(
                &session,
                in_key,
                outbound,
                in_counters.clone(),
                move |tq, now| {
                    tq.publish_time_ns = now;
                    if let Some(wait_ns) = t_in.since(tq.seq, now) {
                        tq.bridge_wait_us = (wait_ns / 1_000).clamp(1, u64::from(u32::MAX)) as u32;
                        if let Ok(mut h) = w_in.lock() {
                            let _ = h.record(wait_ns.max(1));
                        }
                    }
                },
            )
            .map_err(link_error)?;
            let outgoing = spawn(
                "states-out",
                ready_tx,
                move || transport::inbound_states(&d, &p, &out_name),
                move |inbound| {
                    pump::local_to_zenoh::<StateSample>(&inbound, &sample_out, &c, |s, now| {
                        t.record(s.seq, now)
                    })
                },
            );
            (incoming, outgoing)
        }
        Side::Controller => {
            let outbound =
                transport::outbound_states(&domain, &prefix, &in_name).map_err(setup_error)?;
            let t_in = times.clone();
            let incoming = pump::zenoh_to_local::<StateSample>(
                &session,
                in_key,
                outbound,
                in_counters.clone(),
                move |s, now| {
                    s.publish_time_ns = now;
                    t_in.record(s.seq, now);
                },
            )
            .map_err(link_error)?;
            let outgoing = spawn(
                "torques-out",
                ready_tx,
                move || transport::inbound_torques(&d, &p, &out_name),
                move |inbound| {
                    pump::local_to_zenoh::<TorqueSample>(&inbound, &sample_out, &c, |tq, now| {
                        if let Some(wait_ns) = t.since(tq.seq, now) {
                            if let Ok(mut h) = w.lock() {
                                let _ = h.record(wait_ns.max(1));
                            }
                        }
                    })
                },
            );
            (incoming, outgoing)
        }
    };
    let roles = match args.side {
        Side::Plant => presence::Roles {
            domain: domain.clone(),
            local_peer: wire::plant_node_name(&prefix),
            far_peer: wire::controller_node_name(&prefix),
        },
        Side::Controller => presence::Roles {
            domain: domain.clone(),
            local_peer: wire::controller_node_name(&prefix),
            far_peer: wire::plant_node_name(&prefix),
        },
    };
    let presence = std::thread::Builder::new()
        .name("presence".into())
        .spawn(move || presence::run(&roles, &presence_pub, &presence_sub))
        .expect("spawn the presence thread");
    match ready_rx.recv() {
        Ok(Ok(())) => {}
        Ok(Err(e)) => {
            armhil::timing::request_stop();
            return Err(e);
        }
        Err(_) => return Err("a bridge thread ended during setup".into()),
    }
    let side = match args.side {
        Side::Plant => "plant",
        Side::Controller => "controller",
    };
    eprintln!(
        "armhil-bridge: {side} side of prefix {prefix:?} in domain {domain:?}, Zenoh listen {:?} connect {:?}; Ctrl-C stops",
        args.listen, args.connect
    );
    let started = Instant::now();
    watch(args, &session, &out_counters, &in_counters);
    let _ = outgoing.join();
    let _ = presence.join();
    let summary = Summary::new(
        side,
        &prefix,
        started.elapsed(),
        &out_counters,
        &in_counters,
        waits.lock().ok().map(|h| h.clone()),
    );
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
fn watch(args: &Args, session: &zenoh::Session, out: &Counters, inbound: &Counters) {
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
