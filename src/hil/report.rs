//! The HIL report: deadline compliance, latency percentiles, .hgrm files and a latency plot.

use std::path::Path;

use serde::Serialize;

use super::plant_loop::TickCounters;
use super::HilError;
use crate::config::{HilConfig, HilMode};
use crate::record::RecordingSummary;
use crate::sim::RunSummary;
use crate::timing::{table_header, LatencyHistogram, RtGuard};

/// The four histograms of a run.
#[derive(Clone, Debug)]
pub(super) struct LatencySet {
    pub round_trip: LatencyHistogram,
    pub wake_lateness: LatencyHistogram,
    pub step_compute: LatencyHistogram,
    pub controller_compute: LatencyHistogram,
}

impl LatencySet {
    pub fn new() -> Self {
        LatencySet {
            round_trip: LatencyHistogram::new("round_trip"),
            wake_lateness: LatencyHistogram::new("plant_wake_lateness"),
            step_compute: LatencyHistogram::new("plant_step_compute"),
            controller_compute: LatencyHistogram::new("controller_compute"),
        }
    }

    fn all(&self) -> [&LatencyHistogram; 4] {
        [
            &self.round_trip,
            &self.wake_lateness,
            &self.step_compute,
            &self.controller_compute,
        ]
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
    pub passed: bool,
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
        HilReport {
            scenario: scenario.to_string(),
            prefix: prefix.to_string(),
            mode: hil.mode,
            period_s,
            deadline_us: hil.deadline_us,
            counters: *c,
            compliance_percent: compliance,
            required_compliance_percent: hil.required_compliance_percent,
            passed: compliance >= hil.required_compliance_percent
                && !c.interrupted
                && recording.error.is_none(),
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
        }
    }

    /// The report as printed at the end of a run.
    pub fn text(&self) -> String {
        let mut lines = vec![
            format!(
                "armhil HIL report: {} ({:?}, prefix {}, period {} ms, deadline {} us)",
                self.scenario,
                self.mode,
                self.prefix,
                self.period_s * 1e3,
                self.deadline_us
            ),
            format!(
                "ticks {}  answered in time {}  missed {}  compliance {:.3} % (required {:.1} %): {}",
                self.counters.ticks,
                self.counters.answered,
                self.counters.missed,
                self.compliance_percent,
                self.required_compliance_percent,
                if self.passed { "PASS" } else { "FAIL" }
            ),
            format!(
                "stale torques {}  invalid torques {}  overrun ticks {}  faults {} ({} ticks braked, {} resumed)  controller deaths seen {}",
                self.counters.stale_torques,
                self.counters.invalid_torques,
                self.counters.overrun_ticks,
                self.counters.faults_entered,
                self.counters.faulted_ticks,
                self.counters.resumed,
                self.counters.controller_deaths_seen
            ),
            table_header(),
        ];
        lines.extend(self.latency.iter().map(|l| l.row.clone()));
        if let Some(e) = &self.plant.max_abs_error_after_0p5s_rad {
            lines.push(format!(
                "max |e| after 0.5 s [rad]: {}",
                e.iter()
                    .map(|x| format!("{x:.2e}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            ));
        }
        lines.push(format!(
            "recording: {} rows written to {}, {} dropped{}",
            self.rows_written,
            self.recording_path,
            self.rows_dropped,
            if self.counters.interrupted {
                " (run interrupted)"
            } else {
                ""
            }
        ));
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
        lines.join("\n")
    }

    /// Writes report.json, one .hgrm per histogram and latency.png into `dir`.
    pub(super) fn write(&self, dir: &Path, latency: &LatencySet) -> Result<(), HilError> {
        let io = |path: &Path, source| HilError::Io {
            path: path.to_path_buf(),
            source,
        };
        let json_path = dir.join("report.json");
        let json = serde_json::to_string_pretty(self).expect("report serialises");
        std::fs::write(&json_path, json + "\n").map_err(|e| io(&json_path, e))?;
        for h in latency.all() {
            let path = dir.join(format!("{}.hgrm", h.name));
            std::fs::write(&path, h.to_hgrm()).map_err(|e| io(&path, e))?;
        }
        let png = dir.join("latency.png");
        crate::timing::plot_percentiles(&png, "HIL latency distribution", &latency.all()).map_err(
            |e| HilError::Io {
                path: png.clone(),
                source: std::io::Error::other(e),
            },
        )
    }
}
