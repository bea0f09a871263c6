//! The plant process's loop.

use std::path::{Path, PathBuf};

use crate::config::{HilConfig, HilMode, MissPolicy};
use crate::control::Controller;
use crate::dynamics::JointVector;
use crate::record::{Recorder, TickRecord};
use crate::sim::{Row, SimSetup, SummaryAccumulator};
use crate::timing::{self, monotonic_ns, RtOptions, TickWait};
use crate::transport::{self, PeerState, PlantEndpoint};
use crate::wire::{self, plant_flags, StateSample, ABI_VERSION, JOINTS};

use super::report::{HilReport, LatencySet};
use super::HilError;

/// What the plant process needs besides the scenario.
#[derive(Clone, Debug)]
pub struct PlantRunOptions {
    /// iceoryx2 domain ([`crate::transport::DEFAULT_DOMAIN`] unless isolated).
    pub domain: String,
    pub prefix: String,
    pub out_dir: PathBuf,
    pub hil: HilConfig,
}

/// Counters of one run, kept on the stack of the loop.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct TickCounters {
    /// Ticks run (answered + missed).
    pub ticks: u64,
    /// Ticks whose torque arrived in time.
    pub answered: u64,
    pub missed: u64,
    pub stale_torques: u64,
    pub invalid_torques: u64,
    pub overrun_ticks: u64,
    pub faults_entered: u64,
    pub faulted_ticks: u64,
    pub resumed: u64,
    pub controller_deaths_seen: u64,
    pub interrupted: bool,
}

fn state_sample(
    seq: u64,
    sim_time_s: f64,
    measured: &(JointVector<JOINTS>, JointVector<JOINTS>),
    flags: u32,
) -> StateSample {
    StateSample {
        abi_version: ABI_VERSION,
        flags,
        seq,
        sim_time_s,
        publish_time_ns: 0,
        q: measured.0.into(),
        qd: measured.1.into(),
    }
}

/// The recorded tick: the state at `t` and what the plant applies over the period (the
/// sanitised command, or nothing while braked).
fn tick_row(
    setup: &SimSetup<JOINTS>,
    t: f64,
    command: &JointVector<JOINTS>,
    faulted: bool,
) -> Row<JOINTS> {
    let state = setup.plant.state();
    Row {
        t,
        q: state.q,
        qd: state.qd,
        tau: if faulted {
            JointVector::zeros()
        } else {
            setup.plant.sanitized_preview(command)
        },
        desired: setup.controller.desired(t),
    }
}

/// One period: braked while faulted, else stepped with `command`.
fn step(setup: &mut SimSetup<JOINTS>, command: &JointVector<JOINTS>, faulted: bool) {
    if faulted {
        setup.plant.step_braked();
    } else {
        setup.plant.step(command);
    }
}

/// Runs the plant side of a HIL scenario; returns the report (also written to `out_dir`).
pub fn run_plant(
    mut setup: SimSetup<JOINTS>,
    options: &PlantRunOptions,
) -> Result<HilReport, HilError> {
    let hil = &options.hil;
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| HilError::Io { path, source }
    };
    std::fs::create_dir_all(&options.out_dir).map_err(io(&options.out_dir))?;
    if setup.settings.delay_samples != 0 || setup.settings.continuous {
        eprintln!("armhil-plant: note: the scenario's delay_samples/continuous apply to `armhil sim` only; over the wire the delay is what the transport takes");
    }
    let period_s = setup.settings.period_s;
    let period_ns = (period_s * 1e9).round() as u64;
    let steps = setup.settings.steps() as u64;
    let with_reference = setup.controller.desired(0.0).is_some();
    let csv = options.out_dir.join("trajectory.csv");
    let comment = format!(
        "armhil-plant {} ({:?}, prefix {}): tau = torque held over [t, t + period); e = q_des - q; rtt_us = state publish to torque receive",
        setup.name, hil.mode, options.prefix
    );
    // The endpoint first: a refused second plant must not touch the first one's recording.
    let endpoint = PlantEndpoint::open(&options.domain, &options.prefix)?;
    let mut recorder =
        Recorder::<JOINTS>::start(&csv, &comment, with_reference).map_err(io(&csv))?;
    // After the recorder thread exists: it must not inherit the plant's CPU and priority.
    let rt = timing::apply_rt_or_warn(
        "armhil-plant",
        &RtOptions {
            cpu: hil.plant_cpu,
            fifo_priority: hil.plant_priority,
            lock_memory: hil.lock_memory,
            cpu_dma_latency_zero: hil.cpu_dma_latency,
        },
    );
    let mut latency = LatencySet::new();
    let mut counters = TickCounters::default();
    let lockstep = hil.mode == HilMode::Lockstep;
    let base_flags = plant_flags::RUNNING | if lockstep { plant_flags::LOCKSTEP } else { 0 };

    // Handshake: offer state 0 until a controller answers it (either side may start first).
    let started = monotonic_ns();
    let mut first_answer = None;
    while first_answer.is_none() {
        if timing::stop_requested() {
            counters.interrupted = true;
            break;
        }
        if monotonic_ns() - started > hil.startup_timeout_ms * 1_000_000 {
            let _ = recorder.finish();
            let _ = std::fs::remove_file(&csv);
            return Err(HilError::NoController {
                prefix: options.prefix.clone(),
                timeout_ms: hil.startup_timeout_ms,
            });
        }
        let sample = state_sample(
            0,
            0.0,
            setup.plant.measured(),
            base_flags | plant_flags::HANDSHAKE,
        );
        let published = endpoint.publish_state(sample).map_err(HilError::Wire)?;
        let wait = endpoint.wait_torque(0, published + 20_000_000, hil.busy_poll);
        first_answer = wait.torque;
    }

    let tick_wait = if hil.spin_us > 0 {
        TickWait::SleepThenSpin {
            spin_ns: hil.spin_us * 1000,
        }
    } else {
        TickWait::Sleep
    };
    // First deadline: 2 ms ahead, on the millisecond grid plus the phase offset.
    let now = monotonic_ns();
    let start_ns = (now / 1_000_000 + 2) * 1_000_000 + hil.phase_offset_us * 1000;
    let mut last_torque = JointVector::<JOINTS>::zeros();
    let mut consecutive_misses = 0u32;
    let mut faulted = false;
    let mut summary = SummaryAccumulator::<JOINTS>::new();
    let status_every = (hil.status_interval_s / period_s).round() as u64;
    let mut k = 0u64;
    let loop_started = monotonic_ns();
    let interrupted_check: &dyn Fn() -> bool = &timing::stop_requested;
    while k <= steps && !counters.interrupted {
        if !lockstep {
            let deadline = start_ns + k * period_ns;
            let woke = timing::wait_until(deadline, tick_wait, interrupted_check);
            latency
                .wake_lateness
                .record_ns(woke.saturating_sub(deadline));
            // Overrun: integrate the ticks we slept through with the held torque, as misses.
            let behind = woke.saturating_sub(deadline) / period_ns;
            for _ in 0..behind.min(steps - k) {
                counters.overrun_ticks += 1;
                counters.missed += 1;
                counters.ticks += 1;
                let t_skipped = k as f64 * period_s;
                let row = tick_row(&setup, t_skipped, &last_torque, faulted);
                recorder.record(TickRecord {
                    row,
                    round_trip_us: f64::NAN,
                    missed: true,
                    faulted,
                });
                summary.add(&row);
                step(&mut setup, &last_torque, faulted);
                k += 1;
            }
        }
        if timing::stop_requested() {
            counters.interrupted = true;
        }
        let t = k as f64 * period_s;
        let last = k == steps || counters.interrupted;
        let mut flags = base_flags;
        if faulted {
            flags |= plant_flags::FAULTED;
        }
        if last {
            flags |= plant_flags::STOPPING;
        }
        let published = endpoint
            .publish_state(state_sample(k, t, setup.plant.measured(), flags))
            .map_err(HilError::Wire)?;
        let wait = if lockstep {
            let mut w;
            loop {
                w = endpoint.wait_torque(k, monotonic_ns() + 200_000_000, hil.busy_poll);
                if w.torque.is_some() || timing::stop_requested() {
                    break;
                }
                // Slow path (no torque for 200 ms): is the controller still there?
                if transport::peer_state(
                    &options.domain,
                    &wire::controller_node_name(&options.prefix),
                ) != PeerState::Alive
                {
                    counters.controller_deaths_seen += 1;
                    endpoint.cleanup_dead_nodes();
                    eprintln!("armhil-plant: controller on prefix {:?} is gone; stopping the lockstep run at t = {t} s", options.prefix);
                    counters.interrupted = true;
                    break;
                }
                let _ = endpoint.publish_state(state_sample(k, t, setup.plant.measured(), flags));
            }
            w
        } else {
            endpoint.wait_torque(k, published + hil.deadline_us * 1000, hil.busy_poll)
        };
        counters.stale_torques += wait.stale;
        counters.invalid_torques += wait.invalid;
        if wait.peer_dead {
            counters.controller_deaths_seen += 1;
        }
        counters.ticks += 1;
        let (applied, missed, rtt_us) = match wait.torque {
            Some((torque, received)) => {
                counters.answered += 1;
                consecutive_misses = 0;
                latency
                    .round_trip
                    .record_ns(received.saturating_sub(published));
                latency.controller_compute.record_ns(torque.compute_time_ns);
                if faulted && hil.resume_after_fault {
                    faulted = false;
                    counters.resumed += 1;
                    eprintln!("armhil-plant: controller answers again at t = {t:.3} s: resuming");
                }
                last_torque = JointVector::from(torque.tau);
                (
                    last_torque,
                    false,
                    (received.saturating_sub(published)) as f64 / 1e3,
                )
            }
            None => {
                counters.missed += 1;
                consecutive_misses += 1;
                if consecutive_misses == hil.max_consecutive_misses && !faulted {
                    faulted = true;
                    counters.faults_entered += 1;
                    eprintln!(
                        "armhil-plant: {} consecutive deadline misses at t = {t:.3} s: controller dead or stalled; braking (holding position)",
                        consecutive_misses
                    );
                    // Off the hot path from here on (we are braked): clear what a dead peer left.
                    endpoint.cleanup_dead_nodes();
                }
                let held = match hil.on_miss {
                    MissPolicy::HoldLast => last_torque,
                    MissPolicy::Zero => JointVector::<JOINTS>::zeros(),
                };
                (held, true, f64::NAN)
            }
        };
        let row = tick_row(&setup, t, &applied, faulted);
        if faulted {
            counters.faulted_ticks += 1;
        }
        recorder.record(TickRecord {
            row,
            round_trip_us: rtt_us,
            missed,
            faulted,
        });
        summary.add(&row);
        if !last {
            let before = monotonic_ns();
            step(&mut setup, &applied, faulted);
            latency.step_compute.record_ns(monotonic_ns() - before);
        }
        if status_every > 0 && k > 0 && k.is_multiple_of(status_every) {
            eprintln!(
                "armhil-plant: t = {t:6.1} s  ticks {}  misses {}  rtt p99 {:.1} us  recorder drops {}",
                counters.ticks,
                counters.missed,
                latency.round_trip.percentile_us(99.0),
                recorder.dropped()
            );
        }
        if last {
            break;
        }
        k += 1;
    }
    if counters.interrupted {
        let why = match timing::stop_signal() {
            0 => "the lockstep controller is gone".to_string(),
            signal => format!("signal {signal}"),
        };
        eprintln!(
            "armhil-plant: stopped ({why}) at t = {:.3} s; flushing the recording",
            k as f64 * period_s
        );
        let _ = endpoint.publish_state(state_sample(
            k,
            k as f64 * period_s,
            setup.plant.measured(),
            base_flags | plant_flags::STOPPING,
        ));
    }
    let loop_wall_time_s = (monotonic_ns() - loop_started) as f64 / 1e9;
    let recording = recorder.finish();
    let plant_summary = summary.finish(setup.plant.faults(), setup.plant.friction_work());
    let mut report = HilReport::new(
        &setup.name,
        &options.prefix,
        hil,
        period_s,
        &counters,
        &latency,
        plant_summary,
        recording,
        rt,
        loop_wall_time_s,
    );
    if let Err(e) = report.write(&options.out_dir, &latency) {
        // A full disk must not hide the report: it is still printed, and the run fails.
        report.output_error = Some(e.to_string());
        report.passed = false;
    }
    Ok(report)
}
