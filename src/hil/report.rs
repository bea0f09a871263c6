//! The HIL report: deadline compliance, latency percentiles, .hgrm files and a latency plot.

use std::path::Path;

use serde::Serialize;

use super::HilError;
use crate::record::RecordingSummary;
use crate::record::RunSummary;
use crate::scenario::{HilConfig, HilMode};
use crate::timing::{table_header, LatencyHistogram, RtGuard};

/// Why a run ended before its last tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// SIGINT or SIGTERM.
    Signal,
    /// Lockstep: the controller's process is gone.
    LockstepControllerGone,
    /// Lockstep: the controller answered a state only with other seqs.
    LockstepWrongSeq,
}

impl StopReason {
    /// For the console, with the signal number when it was a signal.
    pub fn text(self, signal: i32) -> String {
        match self {
            StopReason::Signal => format!("signal {signal}"),
            StopReason::LockstepControllerGone => "the lockstep controller is gone".into(),
            StopReason::LockstepWrongSeq => {
                "the lockstep controller answered with another seq".into()
            }
        }
    }
}

/// Counters of one run, kept on the stack of the loop.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct TickCounters {
    /// Ticks run (answered + missed).
    pub ticks: u64,
    /// Ticks whose torque arrived in time.
    pub answered: u64,
    pub missed: u64,
    /// Torques for a state older than the one awaited (discarded).
    pub stale_torques: u64,
    /// Torques with a wrong ABI version or for a state not published yet (discarded).
    pub invalid_torques: u64,
    /// Ticks the plant slept through (host stall), integrated with the held torque.
    pub overrun_ticks: u64,
    pub faults_entered: u64,
    /// Ticks braked (held at zero velocity) after a fault.
    pub faulted_ticks: u64,
    pub resumed: u64,
    pub controller_deaths_seen: u64,
    /// The run ended before its last tick.
    pub interrupted: bool,
    pub stop_reason: Option<StopReason>,
}

impl TickCounters {
    /// Ends the run early (the first reason is kept).
    pub fn stop(&mut self, reason: StopReason) {
        self.interrupted = true;
        self.stop_reason.get_or_insert(reason);
    }
}

/// The histograms of a run: four always, two more when an armhil-bridge relayed torques.
#[derive(Clone, Debug)]
pub(super) struct LatencySet {
    pub round_trip: LatencyHistogram,
    pub wake_lateness: LatencyHistogram,
    pub step_compute: LatencyHistogram,
    pub controller_compute: LatencyHistogram,
    /// The plant-side bridge's wait from forwarding a state to receiving its torque (the
    /// torque's `bridge_wait_us`): the network both ways, the remote host's hops and the
    /// controller's compute.
    pub bridge_remote: LatencyHistogram,
    /// `round_trip - bridge_remote`: the two iceoryx2 hops between the plant and its bridge.
    pub bridge_local_hops: LatencyHistogram,
}

impl LatencySet {
    pub fn new() -> Self {
        LatencySet {
            round_trip: LatencyHistogram::new("round_trip"),
            wake_lateness: LatencyHistogram::new("plant_wake_lateness"),
            step_compute: LatencyHistogram::new("plant_step_compute"),
            controller_compute: LatencyHistogram::new("controller_compute"),
            bridge_remote: LatencyHistogram::new("bridge_remote"),
            bridge_local_hops: LatencyHistogram::new("bridge_local_hops"),
        }
    }

    /// Splits an answered round trip (ns) when a bridge relayed the torque.
    #[inline]
    pub fn record_bridge_split(&mut self, round_trip_ns: u64, bridge_wait_us: u32) {
        if bridge_wait_us > 0 {
            let remote_ns = u64::from(bridge_wait_us) * 1_000;
            self.bridge_remote.record_ns(remote_ns);
            self.bridge_local_hops
                .record_ns(round_trip_ns.saturating_sub(remote_ns));
        }
    }

    fn all(&self) -> Vec<&LatencyHistogram> {
        let mut all = vec![
            &self.round_trip,
            &self.wake_lateness,
            &self.step_compute,
            &self.controller_compute,
        ];
        if self.bridge_remote.count() > 0 {
            all.extend([&self.bridge_remote, &self.bridge_local_hops]);
        }
        all
    }
}

/// Percentiles of one histogram, µs.
#[derive(Clone, Debug, Serialize)]
pub struct LatencySummary {
    pub name: String,
    pub count: u64,
    pub p50_us: f64,
    pub p90_us: f64,
    pub p99_us: f64,
    pub p99_9_us: f64,
    pub p99_99_us: f64,
    pub max_us: f64,
    /// The table row as printed.
    #[serde(skip)]
    pub row: String,
}

impl LatencySummary {
    fn of(h: &LatencyHistogram) -> Self {
        LatencySummary {
            name: h.name.clone(),
            count: h.count(),
            p50_us: h.percentile_us(50.0),
            p90_us: h.percentile_us(90.0),
            p99_us: h.percentile_us(99.0),
            p99_9_us: h.percentile_us(99.9),
            p99_99_us: h.percentile_us(99.99),
            max_us: h.max_us(),
            row: h.table_row(),
        }
    }
}

/// The verdict of a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "UPPERCASE")]
pub enum Verdict {
    /// Deadlines met, the plant stayed sane, the recording is complete.
    Pass,
    /// A check failed (the report's `failures` say which).
    Fail,
    /// The plant's integration broke down (`plant.diverged`).
    Diverged,
}

impl Verdict {
    /// The process exit code of [`crate::exit_code`].
    pub fn exit_code(self) -> u8 {
        match self {
            Verdict::Pass => crate::exit_code::OK,
            Verdict::Fail => crate::exit_code::FAILED,
            Verdict::Diverged => crate::exit_code::DIVERGED,
        }
    }
}

/// Everything a HIL run reports (`report.json`).
#[derive(Clone, Debug, Serialize)]
pub struct HilReport {
    pub scenario: String,
    pub prefix: String,
    pub mode: HilMode,
    pub period_s: f64,
    pub deadline_us: u64,
    /// Tick, miss and fault counts (flattened into report.json).
    #[serde(flatten)]
    pub counters: TickCounters,
    /// `answered / ticks`, %.
    pub compliance_percent: f64,
    pub required_compliance_percent: f64,
    /// PASS only when `failures` is empty and the plant did not diverge.
    pub verdict: Verdict,
    /// `verdict == PASS`.
    pub passed: bool,
    /// Every check the run failed, one line each.
    pub failures: Vec<String>,
    pub recording_path: String,
    pub rows_written: u64,
    pub rows_dropped: u64,
    /// Why the recording is incomplete (disk full, I/O error), if it is.
    pub recording_error: Option<String>,
    pub latency: Vec<LatencySummary>,
    pub plant: RunSummary,
    pub rt_applied: Vec<String>,
    pub rt_warnings: Vec<String>,
    /// Wall time of the loop (first tick to last), s, and simulated seconds per wall second.
    pub loop_wall_time_s: f64,
    pub real_time_factor: f64,
    /// Report files that could not be written (disk full...), if any.
    pub output_error: Option<String>,
}

impl HilReport {
    #[allow(clippy::too_many_arguments)]
    pub(super) fn new(
        scenario: &str,
        prefix: &str,
        hil: &HilConfig,
        period_s: f64,
        c: &TickCounters,
        latency: &LatencySet,
        plant: RunSummary,
        recording: RecordingSummary,
        rt: RtGuard,
        loop_wall_time_s: f64,
    ) -> Self {
        let compliance = if c.ticks > 0 {
            100.0 * c.answered as f64 / c.ticks as f64
        } else {
            0.0
        };
        let mut report = HilReport {
            scenario: scenario.to_string(),
            prefix: prefix.to_string(),
            mode: hil.mode,
            period_s,
            deadline_us: hil.deadline_us,
            counters: *c,
            compliance_percent: compliance,
            required_compliance_percent: hil.required_compliance_percent,
            verdict: Verdict::Fail,
            passed: false,
            failures: Vec::new(),
            recording_path: recording.path.display().to_string(),
            rows_written: recording.rows_written,
            rows_dropped: recording.rows_dropped,
            recording_error: recording.error.clone(),
            latency: latency
                .all()
                .iter()
                .map(|h| LatencySummary::of(h))
                .collect(),
            plant,
            rt_applied: rt.applied.clone(),
            rt_warnings: rt.warnings.clone(),
            loop_wall_time_s,
            real_time_factor: c.ticks as f64 * period_s / loop_wall_time_s.max(1e-9),
            output_error: None,
        };
        report.judge();
        report
    }

    /// Sets `failures`, `verdict` and `passed` from the fields (call again after changing
    /// one): the verdict is never contradicted by a field of the report.
    pub fn judge(&mut self) {
        let c = &self.counters;
        let f = &self.plant.faults;
        let mut failures = Vec::new();
        if self.compliance_percent < self.required_compliance_percent {
            failures.push(format!(
                "deadline compliance {:.3} % is below the required {:.1} %",
                self.compliance_percent, self.required_compliance_percent
            ));
        }
        if c.interrupted {
            failures.push(format!(
                "the run was stopped early ({})",
                c.stop_reason.map_or("interrupted".into(), |r| r
                    .text(crate::timing::stop_signal()))
            ));
        }
        let bad_torques = f.non_finite_torque + f.out_of_range_torque;
        if bad_torques > 0 {
            failures.push(format!(
                "the controller sent {bad_torques} bad torque values ({} not finite, {} out of range); none was applied",
                f.non_finite_torque, f.out_of_range_torque
            ));
        }
        if c.invalid_torques > 0 {
            failures.push(format!(
                "{} invalid torque samples (wrong ABI version, or a seq of a state not yet published)",
                c.invalid_torques
            ));
        }
        if c.faulted_ticks > 0 {
            failures.push(format!(
                "the plant was braked for {} ticks after {} fault(s)",
                c.faulted_ticks, c.faults_entered
            ));
        }
        if self.plant.diverged {
            failures.push(format!(
                "the plant diverged: {} state resets, max |q| {:.3e} rad, max |qd| {:.3e} rad/s{}",
                f.state_resets,
                self.plant
                    .max_abs_q_rad
                    .iter()
                    .fold(0.0_f64, |a, b| a.max(*b)),
                self.plant
                    .max_abs_qd_rad_s
                    .iter()
                    .fold(0.0_f64, |a, b| a.max(*b)),
                if self.plant.state_finite {
                    ""
                } else {
                    ", a state that was not finite"
                }
            ));
        }
        if let Some(e) = &self.recording_error {
            failures.push(format!("recording failed: {e}"));
        } else if self.rows_dropped > 0 {
            failures.push(format!(
                "the recording is incomplete: {} of {} rows dropped (the recorder fell behind the loop)",
                self.rows_dropped,
                self.rows_written + self.rows_dropped
            ));
        } else if self.rows_written != c.ticks {
            failures.push(format!(
                "the recording is incomplete: {} rows for {} ticks",
                self.rows_written, c.ticks
            ));
        }
        if let Some(e) = &self.output_error {
            failures.push(format!("report files failed: {e}"));
        }
        self.verdict = if self.plant.diverged {
            Verdict::Diverged
        } else if failures.is_empty() {
            Verdict::Pass
        } else {
            Verdict::Fail
        };
        self.passed = self.verdict == Verdict::Pass;
        self.failures = failures;
    }

    /// The report as printed at the end of a run.
    pub fn text(&self) -> String {
        let mut lines = self.tick_lines();
        lines.extend(self.latency.iter().map(|l| l.row.clone()));
        lines.extend(self.plant_lines());
        lines.extend(self.output_lines());
        lines.push(self.verdict_line());
        lines.join("\n")
    }

    /// What the run was, and what happened to its ticks (then the latency table's header).
    fn tick_lines(&self) -> Vec<String> {
        let c = &self.counters;
        vec![
            format!(
                "armhil HIL report: {} ({:?}, prefix {}, period {} ms, deadline {} us)",
                self.scenario,
                self.mode,
                self.prefix,
                self.period_s * 1e3,
                self.deadline_us
            ),
            format!(
                "ticks {}  answered in time {}  missed {}  compliance {:.3} % (required {:.1} %)",
                c.ticks, c.answered, c.missed, self.compliance_percent, self.required_compliance_percent,
            ),
            format!(
                "stale torques {}  invalid torques {}  overrun ticks {}  faults {} ({} ticks braked, {} resumed)  controller deaths seen {}",
                c.stale_torques,
                c.invalid_torques,
                c.overrun_ticks,
                c.faults_entered,
                c.faulted_ticks,
                c.resumed,
                c.controller_deaths_seen
            ),
            table_header(),
        ]
    }

    /// The plant's health and tracking.
    fn plant_lines(&self) -> Vec<String> {
        let f = &self.plant.faults;
        let largest = |v: &[f64]| v.iter().fold(0.0_f64, |a, b| a.max(*b));
        let mut lines = vec![format!(
            "plant: state resets {}  non-finite torques {}  out-of-range torques {}  max |q| {:.3e} rad  max |qd| {:.3e} rad/s  state finite {}",
            f.state_resets,
            f.non_finite_torque,
            f.out_of_range_torque,
            largest(&self.plant.max_abs_q_rad),
            largest(&self.plant.max_abs_qd_rad_s),
            self.plant.state_finite
        )];
        if let Some(e) = &self.plant.max_abs_error_after_0p5s_rad {
            let errors: Vec<String> = e.iter().map(|x| format!("{x:.2e}")).collect();
            lines.push(format!("max |e| after 0.5 s [rad]: {}", errors.join(" ")));
        }
        lines
    }

    /// The recording, the loop's speed, the files and the RT settings.
    fn output_lines(&self) -> Vec<String> {
        let interrupted = if self.counters.interrupted {
            " (run interrupted)"
        } else {
            ""
        };
        let mut lines = vec![format!(
            "recording: {} rows written to {}, {} dropped{interrupted}",
            self.rows_written, self.recording_path, self.rows_dropped,
        )];
        if let Some(e) = &self.recording_error {
            lines.push(format!(
                "recording FAILED: {e}; the CSV holds the first {} rows, {} were not recorded",
                self.rows_written, self.rows_dropped
            ));
        }
        lines.push(format!(
            "loop: {:.3} s wall for {:.3} s simulated ({:.1}x real time)",
            self.loop_wall_time_s,
            self.counters.ticks as f64 * self.period_s,
            self.real_time_factor
        ));
        if let Some(e) = &self.output_error {
            lines.push(format!("report files FAILED: {e}"));
        }
        if !self.rt_warnings.is_empty() {
            lines.push(format!(
                "RT settings not applied: {}",
                self.rt_warnings.join("; ")
            ));
        }
        lines
    }

    /// `verdict: PASS`, or the verdict with every failure.
    fn verdict_line(&self) -> String {
        match self.verdict {
            Verdict::Pass => "verdict: PASS (deadlines met, plant sane, recording complete)".into(),
            v => format!(
                "verdict: {}: {}",
                if v == Verdict::Diverged {
                    "DIVERGED"
                } else {
                    "FAIL"
                },
                self.failures.join("; ")
            ),
        }
    }

    /// Records a run file that could not be written (`output_error`: the run fails) and
    /// judges again.
    pub(super) fn fail_output(&mut self, error: String) {
        self.output_error = Some(error);
        self.judge();
    }

    /// Writes report.json into `dir`, the run's last file: it says whether the others were
    /// written. If it cannot be written, `output_error` says so (the text report shows it).
    pub(super) fn write_json(&mut self, dir: &Path) {
        let json_path = dir.join("report.json");
        let json = serde_json::to_string_pretty(self).expect("report serialises");
        if let Err(e) = std::fs::write(&json_path, json + "\n") {
            self.fail_output(format!("{}: {e}", json_path.display()));
        }
    }

    /// Writes one .hgrm per histogram and latency.png into `dir`. They need the histograms
    /// only, so the plant writes them while its recorder is still syncing the recording.
    pub(super) fn write_latency_files(dir: &Path, latency: &LatencySet) -> Result<(), HilError> {
        for h in latency.all() {
            let path = dir.join(format!("{}.hgrm", h.name));
            std::fs::write(&path, h.to_hgrm()).map_err(|source| HilError::Io { path, source })?;
        }
        let png = dir.join("latency.png");
        crate::plot::plot_percentiles(&png, "HIL latency distribution", &latency.all()).map_err(
            |e| HilError::Io {
                path: png.clone(),
                source: std::io::Error::other(e),
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::JointVector;
    use crate::plant::FaultCounters;
    use crate::record::SummaryAccumulator;

    /// The report of a clean 10-tick run whose recording is `recording`.
    fn report_with(recording: RecordingSummary) -> HilReport {
        let counters = TickCounters {
            ticks: 10,
            answered: 10,
            ..TickCounters::default()
        };
        let plant = SummaryAccumulator::<6>::new()
            .finish(&FaultCounters::default(), &JointVector::<6>::zeros());
        HilReport::new(
            "test",
            "test",
            &HilConfig::default(),
            1e-3,
            &counters,
            &LatencySet::new(),
            plant,
            recording,
            RtGuard::default(),
            0.01,
        )
    }

    fn recording(rows_written: u64, rows_dropped: u64) -> RecordingSummary {
        RecordingSummary {
            path: "trajectory.csv".into(),
            rows_written,
            rows_dropped,
            error: None,
        }
    }

    #[test]
    fn a_complete_recording_passes() {
        let report = report_with(recording(10, 0));
        assert_eq!(report.verdict, Verdict::Pass, "{:?}", report.failures);
        assert!(report.passed);
    }

    #[test]
    fn a_recording_that_dropped_rows_fails_the_run_and_says_how_many() {
        let report = report_with(recording(7, 3));
        assert_eq!(report.verdict, Verdict::Fail);
        assert!(!report.passed);
        assert_eq!(
            report.failures,
            ["the recording is incomplete: 3 of 10 rows dropped (the recorder fell behind the loop)"]
        );
        assert!(report.text().contains("verdict: FAIL"), "{}", report.text());
    }

    #[test]
    fn a_recording_without_a_row_for_every_tick_fails_the_run() {
        for rows in [9, 11] {
            let report = report_with(recording(rows, 0));
            assert_eq!(report.verdict, Verdict::Fail);
            assert_eq!(
                report.failures,
                [format!(
                    "the recording is incomplete: {rows} rows for 10 ticks"
                )]
            );
        }
    }

    #[test]
    fn a_failed_recording_is_one_failure_that_names_its_error() {
        let report = report_with(RecordingSummary {
            error: Some("trajectory.csv: No space left on device".into()),
            ..recording(7, 3)
        });
        assert_eq!(
            report.failures,
            ["recording failed: trajectory.csv: No space left on device"]
        );
    }
}
