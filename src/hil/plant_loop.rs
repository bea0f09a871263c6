//! The plant process's loop, in the shape of a robot's control node: handshake once, then per
//! period wait for the tick, publish the state (write), take the torque (read), step the
//! plant (update) and record; finish with the report.

use std::path::{Path, PathBuf};

use crate::dynamics::JointVector;
use crate::record::{Recorder, Row, RunFolder, SummaryAccumulator, TickRecord, WhenFull};
use crate::scenario::{HilConfig, HilMode, MissPolicy, PlantSide};
use crate::timing::{self, monotonic_ns, RtGuard, RtOptions, TickWait};
use crate::transport::{self, PeerState, PlantEndpoint, TorqueWait};
use crate::view::{LiveOptions, LiveServer, RunView, ViewSetup, RUN_MCAP};
use crate::wire::{self, plant_flags, StateSample, WireMismatch};

use super::miss_tracker::{MissEvent, MissTracker};
use super::report::{HilReport, LatencySet, StopReason, TickCounters};
use super::yield_backoff::YieldBackoff;
use super::HilError;

/// What the plant process needs besides the scenario.
#[derive(Clone, Debug)]
pub struct PlantRunOptions {
    /// iceoryx2 domain ([`crate::transport::DEFAULT_DOMAIN`] unless isolated).
    pub domain: String,
    pub prefix: String,
    /// The run's folder (new or empty), or None for a new `<out_parent>/<run id>/`.
    pub out_dir: Option<PathBuf>,
    pub out_parent: PathBuf,
    pub hil: HilConfig,
    /// Only torques carrying this token count (0: any controller; `armhil run` sets one).
    pub run_token: u32,
    /// Stream the run to Foxglove while it goes (`--live`).
    pub live: Option<LiveOptions>,
}

/// The recording's name in the run folder.
const TRAJECTORY_CSV: &str = "trajectory.csv";
/// The files written as `.partial` and renamed when the run completes.
const RECORDINGS: [&str; 2] = [TRAJECTORY_CSV, RUN_MCAP];

/// Silence after which a lockstep plant asks whether its controller is still there, ns.
const LOCKSTEP_CHECK_NS: u64 = 200_000_000;
/// How often the handshake state is offered, ns.
const HANDSHAKE_EVERY_NS: u64 = 20_000_000;

/// The loop's clock, converted to ns once.
#[derive(Clone, Copy, Debug)]
struct LoopClock {
    period_s: f64,
    period_ns: u64,
    deadline_ns: u64,
    /// The last tick's index (`duration / period`).
    steps: u64,
    /// The first tick's deadline (CLOCK_MONOTONIC, ns).
    start_ns: u64,
    wait: TickWait,
    /// A status line every this many ticks (0: none).
    status_every: u64,
}

impl LoopClock {
    fn new(period_s: f64, steps: u64, hil: &HilConfig) -> Self {
        LoopClock {
            period_s,
            period_ns: (period_s * 1e9).round() as u64,
            deadline_ns: hil.deadline_us * 1000,
            steps,
            start_ns: 0,
            status_every: (hil.status_interval_s / period_s).round() as u64,
            wait: if hil.spin_us > 0 {
                TickWait::SleepThenSpin {
                    spin_ns: hil.spin_us * 1000,
                }
            } else {
                TickWait::Sleep
            },
        }
    }

    /// First deadline: 2 ms ahead, on the millisecond grid plus the phase offset.
    fn start(&mut self, phase_offset_us: u64) {
        self.start_ns = (monotonic_ns() / 1_000_000 + 2) * 1_000_000 + phase_offset_us * 1000;
    }

    fn tick_deadline(&self, k: u64) -> u64 {
        self.start_ns + k * self.period_ns
    }

    fn time(&self, k: u64) -> f64 {
        k as f64 * self.period_s
    }
}

/// One HIL run of the plant side.
struct PlantLoop<'a, const N: usize> {
    setup: PlantSide<N>,
    options: &'a PlantRunOptions,
    folder: RunFolder,
    endpoint: PlantEndpoint,
    recorder: Recorder<N>,
    rt: RtGuard,
    clock: LoopClock,
    lockstep: bool,
    base_flags: u32,
    latency: LatencySet,
    counters: TickCounters,
    misses: MissTracker,
    summary: SummaryAccumulator<N>,
    last_torque: JointVector<N>,
    /// Wall time of the ticks (first to last), s.
    loop_wall_time_s: f64,
    /// This tick's wake-up lateness, µs (NaN: none measured), for the recording.
    wake_lateness_us: f64,
    /// The last plant step's compute time, µs (NaN: none yet), for the recording: its
    /// preparation while the torque was awaited plus the step after it arrived.
    step_us: f64,
    /// Whether the plant prepares each step while it waits for the torque: unless the
    /// controller is placed on its core, where the two take turns and nothing overlaps.
    prepare_ahead: bool,
    /// With `prepare_ahead`, tick k's record (taken before its step, its reference sample
    /// still to come) waits until state k+1 is out: the recording is then done while the
    /// controller computes, not between a torque and the next state. Every way out of the
    /// ticks writes it ([`PlantLoop::write_pending_record`]).
    pending_record: Option<TickRecord<N>>,
    /// How each lockstep wait goes (the configured yield, unless the controller does not
    /// yield back: [`YieldBackoff`]).
    yield_backoff: YieldBackoff,
}

/// Runs the plant side of a HIL scenario; returns the report (also written to `out_dir`).
pub fn run_plant<const N: usize>(
    setup: PlantSide<N>,
    options: &PlantRunOptions,
) -> Result<HilReport, HilError> {
    let mut run = PlantLoop::open(setup, options)?;
    if let Err(e) = run.handshake() {
        run.abandon();
        return Err(e);
    }
    if run.counters.stop_reason.is_some() {
        let prefix = options.prefix.clone();
        run.abandon();
        return Err(HilError::InterruptedBeforeStart { prefix });
    }
    run.run_ticks()?;
    Ok(run.finish())
}

fn state_sample<const N: usize>(
    seq: u64,
    t: f64,
    measured: &(JointVector<N>, JointVector<N>),
    flags: u32,
) -> StateSample {
    StateSample::new(seq, t, measured.0.as_slice(), measured.1.as_slice(), flags)
}

impl<'a, const N: usize> PlantLoop<'a, N> {
    /// Takes the run folder (its own: no other run's files are touched), opens the
    /// endpoint, starts the recorder, then applies the RT settings (after the recorder thread
    /// exists: it must not inherit the plant's CPU and priority).
    fn open(setup: PlantSide<N>, options: &'a PlantRunOptions) -> Result<Self, HilError> {
        let hil = &options.hil;
        let folder = RunFolder::create(options.out_dir.as_deref(), &options.out_parent)?;
        if setup.settings.continuous {
            crate::note!("armhil-plant: note: the scenario's `continuous` applies to `armhil sim` only; over the wire the controller runs once per period");
        }
        let clock = LoopClock::new(setup.settings.period_s, setup.settings.steps() as u64, hil);
        let csv = folder.partial(TRAJECTORY_CSV);
        let comment = format!(
            "armhil-plant {} ({:?}, prefix {}): tau = torque held over [t, t + period); e = q_des - q; rtt_us = state publish to torque receive",
            setup.name, hil.mode, options.prefix
        );
        let endpoint =
            match PlantEndpoint::open(&options.domain, &options.prefix, options.run_token, N) {
                Ok(e) => e,
                Err(e) => {
                    folder.abandon(&[]);
                    return Err(e.into());
                }
            };
        let with_reference = setup.reference.is_some();
        let view = match Self::view(&setup, options, &folder) {
            Ok(v) => v,
            Err(e) => {
                folder.abandon(&RECORDINGS);
                return Err(e);
            }
        };
        // Lockstep has no deadline: the loop waits for the writer rather than drop a row.
        let when_full = match hil.mode {
            HilMode::Lockstep => WhenFull::Wait,
            HilMode::Realtime => WhenFull::Drop,
        };
        // Every tick, 0 to `steps`, is one row.
        let rows = setup.settings.steps() + 1;
        let recorder =
            match Recorder::<N>::start(&csv, &comment, with_reference, view, when_full, rows) {
                Ok(r) => r,
                Err(e) => {
                    folder.abandon(&RECORDINGS);
                    return Err(io(&csv)(e));
                }
            };
        let rt = timing::apply_rt_or_warn(
            "armhil-plant",
            &RtOptions {
                cpu: hil.plant_cpu,
                fifo_priority: hil.plant_priority,
                lock_memory: hil.lock_memory,
                cpu_dma_latency_zero: hil.cpu_dma_latency,
            },
        );
        let lockstep = hil.mode == HilMode::Lockstep;
        Ok(PlantLoop {
            setup,
            options,
            folder,
            endpoint,
            recorder,
            rt,
            clock,
            lockstep,
            base_flags: plant_flags::RUNNING | if lockstep { plant_flags::LOCKSTEP } else { 0 },
            latency: LatencySet::new(),
            counters: TickCounters::default(),
            misses: MissTracker::new(hil.max_consecutive_misses, hil.resume_after_fault),
            summary: SummaryAccumulator::new(),
            last_torque: JointVector::zeros(),
            loop_wall_time_s: 0.0,
            wake_lateness_us: f64::NAN,
            step_us: f64::NAN,
            prepare_ahead: !hil.shares_a_core(),
            pending_record: None,
            yield_backoff: YieldBackoff::new(hil.waiting()),
        })
    }

    /// run.mcap (partial until the run completes) and, with `--live`, the started server
    /// (before the RT settings: its threads must not inherit them).
    fn view(
        setup: &PlantSide<N>,
        options: &PlantRunOptions,
        folder: &RunFolder,
    ) -> Result<RunView<N>, HilError> {
        let live = match &options.live {
            Some(live) => {
                let server = LiveServer::start(live.clone()).map_err(HilError::Live)?;
                crate::note!(
                    "armhil-plant: live view on ws://{} (Foxglove: open connection, Foxglove WebSocket)",
                    server.address()
                );
                Some(server)
            }
            None => None,
        };
        Ok(RunView::create(
            &folder.partial(RUN_MCAP),
            setup.settings.period_s,
            ViewSetup {
                model: setup.plant.model(),
                with_reference: setup.reference.is_some(),
                with_timing: true,
                live,
            },
        )?)
    }

    /// Offers a HANDSHAKE state (seq [`wire::HANDSHAKE_SEQ`]) until a controller answers it
    /// (either side may start first); later answers to it are dropped uncounted.
    fn handshake(&mut self) -> Result<(), HilError> {
        let hil = &self.options.hil;
        let started = monotonic_ns();
        loop {
            if timing::stop_requested() {
                self.counters.stop(StopReason::Signal);
                return Ok(());
            }
            if monotonic_ns() - started > hil.startup_timeout_ms * 1_000_000 {
                return Err(HilError::NoController {
                    prefix: self.options.prefix.clone(),
                    timeout_ms: hil.startup_timeout_ms,
                });
            }
            let sample = state_sample(
                wire::HANDSHAKE_SEQ,
                0.0,
                self.setup.plant.measured(),
                self.base_flags | plant_flags::HANDSHAKE,
            );
            let published = self
                .endpoint
                .publish_state(sample)
                .map_err(HilError::Wire)?;
            let deadline = published + HANDSHAKE_EVERY_NS;
            let wait = self
                .endpoint
                .wait_torque(wire::HANDSHAKE_SEQ, deadline, hil.waiting());
            if wait.sample.is_some() {
                return Ok(());
            }
            if let Some(controller) = self.endpoint.mismatched_joints() {
                return Err(HilError::Mismatch(WireMismatch::Joints {
                    plant: N as u32,
                    controller: controller as usize,
                    side: "the controller that answered",
                }));
            }
        }
    }

    fn publish(&self, k: u64, flags: u32) -> Result<u64, HilError> {
        let sample = state_sample(k, self.clock.time(k), self.setup.plant.measured(), flags);
        self.endpoint.publish_state(sample).map_err(HilError::Wire)
    }

    /// The periods of the run, `t = 0 ..= duration`.
    fn run_ticks(&mut self) -> Result<(), HilError> {
        self.clock.start(self.options.hil.phase_offset_us);
        let loop_started = monotonic_ns();
        let mut k = 0u64;
        while k <= self.clock.steps && self.counters.stop_reason.is_none() {
            if !self.lockstep {
                k = self.wait_for_tick(k);
            }
            if timing::stop_requested() {
                self.counters.stop(StopReason::Signal);
            }
            let last = k == self.clock.steps || self.counters.stop_reason.is_some();
            if let Err(e) = self.tick(k, last) {
                self.write_pending_record();
                return Err(e);
            }
            self.status_line(k);
            if last {
                break;
            }
            k += 1;
        }
        if let Some(reason) = self.counters.stop_reason {
            crate::note!(
                "armhil-plant: stopped ({}) at t = {:.3} s; flushing the recording",
                reason.text(timing::stop_signal()),
                self.clock.time(k)
            );
            let _ = self.publish(k, self.base_flags | plant_flags::STOPPING);
        }
        self.loop_wall_time_s = (monotonic_ns() - loop_started) as f64 / 1e9;
        Ok(())
    }

    /// Ticks the plant slept through (an overrun: its process or the host stalled) are
    /// recorded as misses and integrated with the held torque, or braked once faulted; they
    /// count toward the fault like any miss, and a stall past the threshold brakes at once,
    /// before the first of them. Returns the tick to run now.
    fn catch_up(&mut self, k: u64, woke_ns: u64) -> u64 {
        let deadline = self.clock.tick_deadline(k);
        let behind =
            (woke_ns.saturating_sub(deadline) / self.clock.period_ns).min(self.clock.steps - k);
        if behind == 0 {
            return k;
        }
        if self.misses.missed_many(behind) == MissEvent::Faulted {
            self.enter_fault(
                k,
                format_args!(
                    "the plant slept through {behind} ticks (its process or host stalled)"
                ),
            );
        }
        let mut k = k;
        for _ in 0..behind {
            self.counters.overrun_ticks += 1;
            self.counters.missed += 1;
            self.counters.ticks += 1;
            let held = self.last_torque;
            self.wake_lateness_us = f64::NAN;
            self.apply(k, &held, true, (f64::NAN, f64::NAN), Some(0));
            k += 1;
        }
        k
    }

    fn wait_for_tick(&mut self, k: u64) -> u64 {
        let deadline = self.clock.tick_deadline(k);
        let woke = timing::wait_until(deadline, self.clock.wait, &timing::stop_requested);
        let late_ns = woke.saturating_sub(deadline);
        self.latency.wake_lateness.record_ns(late_ns);
        self.wake_lateness_us = late_ns as f64 / 1e3;
        self.catch_up(k, woke)
    }

    /// One period: publish state k, take its torque, record, step.
    fn tick(&mut self, k: u64, last: bool) -> Result<(), HilError> {
        let mut flags = self.base_flags;
        if self.misses.faulted() {
            flags |= plant_flags::FAULTED;
        }
        if last {
            flags |= plant_flags::STOPPING;
        }
        let (stale, invalid) = self.endpoint.discard_queued_torques(k);
        self.counters.stale_torques += stale;
        self.counters.invalid_torques += invalid;
        let published = self.publish(k, flags)?;
        let prepare_ns = self.prepare_step(last);
        self.write_pending_record();
        let wait = if self.lockstep {
            self.wait_lockstep(k, flags)?
        } else {
            let deadline = published + self.clock.deadline_ns;
            self.endpoint
                .wait_torque(k, deadline, self.options.hil.waiting())
        };
        self.counters.stale_torques += wait.stale;
        self.counters.invalid_torques += wait.invalid;
        if wait.peer_dead {
            self.counters.controller_deaths_seen += 1;
        }
        self.counters.ticks += 1;
        let mut compute_us = f64::NAN;
        let (command, missed, rtt_us) = match wait.sample {
            Some((torque, received)) => {
                let rtt_ns = received.saturating_sub(published);
                self.counters.answered += 1;
                self.latency.round_trip.record_ns(rtt_ns);
                self.latency
                    .record_bridge_split(rtt_ns, torque.bridge_wait_us);
                self.latency
                    .controller_compute
                    .record_ns(torque.compute_time_ns);
                compute_us = torque.compute_time_ns as f64 / 1e3;
                if self.misses.answered() == MissEvent::Resumed {
                    self.counters.resumed += 1;
                    crate::note!(
                        "armhil-plant: controller answers again at t = {:.3} s: resuming",
                        self.clock.time(k)
                    );
                }
                self.last_torque = JointVector::from_column_slice(torque.torques());
                (self.last_torque, false, rtt_ns as f64 / 1e3)
            }
            None => {
                self.counters.missed += 1;
                if self.misses.missed() == MissEvent::Faulted {
                    self.enter_fault(
                        k,
                        format_args!(
                            "{} consecutive deadline misses (controller dead or stalled)",
                            self.misses.consecutive()
                        ),
                    );
                }
                let held = match self.options.hil.on_miss {
                    MissPolicy::HoldLast => self.last_torque,
                    MissPolicy::Zero => JointVector::zeros(),
                };
                (held, true, f64::NAN)
            }
        };
        let step = (!last).then_some(prepare_ns);
        self.apply(k, &command, missed, (rtt_us, compute_us), step);
        self.wake_lateness_us = f64::NAN;
        Ok(())
    }

    /// While the controller computes: the part of the coming step that needs no torque
    /// (none on the run's last tick, nor while braked). Returns the time it took, ns.
    fn prepare_step(&mut self, last: bool) -> u64 {
        if !self.prepare_ahead || last || self.misses.faulted() {
            return 0;
        }
        let before = monotonic_ns();
        self.setup.plant.prepare();
        monotonic_ns() - before
    }

    /// Lockstep: waits for torque k however long it takes, while the controller lives. After
    /// 200 ms of silence it clears what dead peers left (a dead peer's notifier can make the
    /// plant wait on the wrong wake-up: docs/wire.md "Wake-ups") and checks the controller's
    /// node: gone, the run ends; alive but its answers carried another seq, the run ends too
    /// (waiting would deadlock: the controller waits for the next state); otherwise state k is
    /// offered again.
    fn wait_lockstep(&mut self, k: u64, flags: u32) -> Result<TorqueWait, HilError> {
        let mut total = TorqueWait::default();
        loop {
            let waiting = self.yield_backoff.next();
            let began = monotonic_ns();
            let w = self
                .endpoint
                .wait_torque(k, began + LOCKSTEP_CHECK_NS, waiting);
            if w.sample.is_some() {
                self.yield_backoff.answered_since(waiting, began);
            }
            total.stale += w.stale;
            total.invalid += w.invalid;
            total.peer_dead |= w.peer_dead;
            if w.sample.is_some() || timing::stop_requested() {
                total.sample = w.sample;
                return Ok(total);
            }
            let t = self.clock.time(k);
            let controller = wire::controller_node_name(&self.options.prefix);
            self.endpoint.cleanup_dead_nodes();
            if transport::peer_state(&self.options.domain, &controller) != PeerState::Alive {
                self.counters.controller_deaths_seen += 1;
                crate::note!("armhil-plant: controller on prefix {:?} is gone; stopping the lockstep run at t = {t} s", self.options.prefix);
                self.counters.stop(StopReason::LockstepControllerGone);
                return Ok(total);
            }
            if total.stale + total.invalid > 0 {
                crate::note!(
                    "armhil-plant: lockstep state {k} (t = {t} s) was answered only with other seqs ({} stale, {} invalid) for 200 ms; a lockstep controller answers each state with its seq: stopping the run",
                    total.stale, total.invalid
                );
                self.counters.stop(StopReason::LockstepWrongSeq);
                return Ok(total);
            }
            self.publish(k, flags)?;
        }
    }

    fn enter_fault(&mut self, k: u64, why: std::fmt::Arguments) {
        self.counters.faults_entered += 1;
        crate::note!(
            "armhil-plant: {why} at t = {:.3} s: braking (holding position)",
            self.clock.time(k)
        );
        // Off the hot path from here on (we are braked): clear what a dead peer left.
        self.endpoint.cleanup_dead_nodes();
    }

    /// Tick k's update: actuate `command` (sanitised, or none while braked), record the tick
    /// with its (round trip, controller compute) µs (held until state k+1 is out when the
    /// plant prepares ahead and a step follows), then, unless it is the run's last (`step`
    /// None), step the plant over the period, timed with the `step` ns its preparation
    /// took.
    fn apply(
        &mut self,
        k: u64,
        command: &JointVector<N>,
        missed: bool,
        answer_us: (f64, f64),
        step: Option<u64>,
    ) {
        let applied = self.actuate(command);
        let record = self.tick_record(k, &applied, missed, answer_us);
        // One held from before goes first (the ticks a stall slept through come back to back).
        self.write_pending_record();
        if self.prepare_ahead && step.is_some() {
            self.pending_record = Some(record);
        } else {
            self.write_record(record);
        }
        if let Some(prepare_ns) = step {
            let before = monotonic_ns();
            self.advance();
            let step_ns = monotonic_ns() - before + prepare_ns;
            self.latency.step_compute.record_ns(step_ns);
            self.step_us = step_ns as f64 / 1e3;
        }
    }

    /// The torque the plant applies over this period: `command` sanitised (bad values
    /// counted), or none while braked.
    fn actuate(&mut self, command: &JointVector<N>) -> JointVector<N> {
        if self.misses.faulted() {
            JointVector::zeros()
        } else {
            self.setup.plant.actuate(command)
        }
    }

    /// Tick k's record: the state at t_k and the torque `applied` over the period, without
    /// its reference sample, which [`PlantLoop::write_record`] adds. Counts the tick as
    /// braked if the plant is faulted.
    fn tick_record(
        &mut self,
        k: u64,
        applied: &JointVector<N>,
        missed: bool,
        (round_trip_us, controller_compute_us): (f64, f64),
    ) -> TickRecord<N> {
        let faulted = self.misses.faulted();
        if faulted {
            self.counters.faulted_ticks += 1;
        }
        let state = self.setup.plant.state();
        TickRecord {
            row: Row {
                t: self.clock.time(k),
                q: state.q,
                qd: state.qd,
                tau: *applied,
                desired: None,
            },
            round_trip_us,
            missed,
            faulted,
            wake_lateness_us: self.wake_lateness_us,
            controller_compute_us,
            plant_step_us: self.step_us,
        }
    }

    /// Adds the reference at the record's time, then hands it to the summary and the recorder.
    fn write_record(&mut self, mut record: TickRecord<N>) {
        let t = record.row.t;
        record.row.desired = self.setup.reference.as_ref().map(|r| r.sample(t));
        self.summary.add(&record.row);
        self.recorder.record(record);
    }

    /// Writes the record that waits for the next state to go out, if one does.
    fn write_pending_record(&mut self) {
        if let Some(record) = self.pending_record.take() {
            self.write_record(record);
        }
    }

    /// One period: braked while faulted, else with the actuated torque held.
    fn advance(&mut self) {
        if self.misses.faulted() {
            self.setup.plant.step_braked();
        } else {
            self.setup.plant.step_actuated();
        }
    }

    fn status_line(&self, k: u64) {
        let every = self.clock.status_every;
        if every > 0 && k > 0 && k.is_multiple_of(every) {
            crate::note!(
                "armhil-plant: t = {:6.1} s  ticks {}  misses {}  rtt p99 {:.1} us  recorder drops {}",
                self.clock.time(k),
                self.counters.ticks,
                self.counters.missed,
                self.latency.round_trip.percentile_us(99.0),
                self.recorder.dropped()
            );
        }
    }

    /// No run happened: the header-only recording and the run folder go.
    fn abandon(self) {
        let _ = self.recorder.finish();
        self.folder.abandon(&RECORDINGS);
    }

    /// Flushes the recording and writes the report (a full disk must not hide it: the report
    /// is still printed, and the run fails).
    fn finish(mut self) -> HilReport {
        self.write_pending_record();
        let dir = self.folder.path().to_path_buf();
        // The latency files are written while the recorder thread drains and syncs
        // trajectory.csv (4 to 13 ms here), not after it.
        self.recorder.close();
        let latency_files = HilReport::write_latency_files(&dir, &self.latency);
        let mut recording = self.recorder.finish();
        recording.path = dir.join(TRAJECTORY_CSV);
        let plant_summary = self
            .summary
            .finish(self.setup.plant.faults(), self.setup.plant.friction_work());
        let mut report = HilReport::new(
            &self.setup.name,
            &self.options.prefix,
            &self.options.hil,
            self.clock.period_s,
            &self.counters,
            &self.latency,
            plant_summary,
            recording,
            self.rt,
            self.loop_wall_time_s,
        );
        if let Err(e) = latency_files {
            report.fail_output(e.to_string());
        }
        report.write_json(&dir);
        if let Err(e) = self.folder.complete(&RECORDINGS) {
            report.fail_output(format!(
                "{}: cannot complete the run folder: {e}",
                dir.display()
            ));
            report.write_json(&dir);
        }
        report
    }
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> HilError {
    let path = path.to_path_buf();
    move |source| HilError::Io { path, source }
}
