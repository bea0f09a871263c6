//! `summary.json` and the table printed at the end of `armhil sim`.

use serde::Serialize;

use super::{Row, RunRecord};
use crate::plant::FaultCounters;

/// Start of the window over which tracking errors are summarised, s (after the initial
/// transient from rest).
pub const ERROR_WINDOW_START_S: f64 = 0.5;

/// A joint position beyond this is a diverged integration, not motion, rad.
pub const DIVERGED_Q_RAD: f64 = 1e4;
/// A joint velocity beyond this is a diverged integration, not motion, rad/s.
pub const DIVERGED_QD_RAD_S: f64 = 1e5;

/// Figures of one run.
#[derive(Clone, Debug, Serialize)]
pub struct RunSummary {
    /// Per joint max |e| for t >= 0.5 s, rad (absent without a reference).
    pub max_abs_error_after_0p5s_rad: Option<Vec<f64>>,
    /// Per joint RMS of e for t >= 0.5 s, rad.
    pub rms_error_after_0p5s_rad: Option<Vec<f64>>,
    /// Per joint max |tau| over the run, N m.
    pub peak_abs_torque_nm: Vec<f64>,
    /// Per joint friction work, J.
    pub friction_energy_j: Vec<f64>,
    pub final_q: Vec<f64>,
    pub final_qd: Vec<f64>,
    /// Per joint max |q| and |qd| over the run (rad, rad/s).
    pub max_abs_q_rad: Vec<f64>,
    pub max_abs_qd_rad_s: Vec<f64>,
    /// Every recorded state was finite.
    pub state_finite: bool,
    /// The plant's integration broke down: a state that was not finite, one beyond
    /// [`DIVERGED_Q_RAD`] or [`DIVERGED_QD_RAD_S`], or a step the plant had to undo
    /// (`faults.state_resets`). Such a run is never a pass.
    pub diverged: bool,
    pub faults: FaultCounters,
}

impl RunSummary {
    pub fn of<const N: usize>(record: &RunRecord<N>) -> Self {
        let mut acc = SummaryAccumulator::<N>::new();
        for row in &record.rows {
            acc.add(row);
        }
        acc.finish(&record.faults, &record.friction_work)
    }
}

/// Builds a [`RunSummary`] row by row, without keeping the rows (long HIL runs).
#[derive(Clone, Debug)]
pub struct SummaryAccumulator<const N: usize> {
    has_reference: Option<bool>,
    max_abs_error: [f64; N],
    sum_sq_error: [f64; N],
    window_rows: u64,
    peak_torque: [f64; N],
    max_abs_q: [f64; N],
    max_abs_qd: [f64; N],
    state_finite: bool,
    last: Option<Row<N>>,
}

impl<const N: usize> Default for SummaryAccumulator<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> SummaryAccumulator<N> {
    pub fn new() -> Self {
        SummaryAccumulator {
            has_reference: None,
            max_abs_error: [0.0; N],
            sum_sq_error: [0.0; N],
            window_rows: 0,
            peak_torque: [0.0; N],
            max_abs_q: [0.0; N],
            max_abs_qd: [0.0; N],
            state_finite: true,
            last: None,
        }
    }

    #[inline]
    pub fn add(&mut self, row: &Row<N>) {
        self.has_reference.get_or_insert(row.desired.is_some());
        for i in 0..N {
            self.peak_torque[i] = self.peak_torque[i].max(row.tau[i].abs());
            self.max_abs_q[i] = self.max_abs_q[i].max(row.q[i].abs());
            self.max_abs_qd[i] = self.max_abs_qd[i].max(row.qd[i].abs());
            self.state_finite &= row.q[i].is_finite() && row.qd[i].is_finite();
        }
        if let Some(d) = &row.desired {
            if row.t >= ERROR_WINDOW_START_S - 1e-12 {
                self.window_rows += 1;
                for i in 0..N {
                    let e = d.q[i] - row.q[i];
                    self.max_abs_error[i] = self.max_abs_error[i].max(e.abs());
                    self.sum_sq_error[i] += e * e;
                }
            }
        }
        self.last = Some(*row);
    }

    pub fn finish(
        &self,
        faults: &FaultCounters,
        friction_work: &crate::dynamics::JointVector<N>,
    ) -> RunSummary {
        let errors = self.has_reference == Some(true) && self.window_rows > 0;
        let diverged = !self.state_finite
            || faults.state_resets > 0
            || self.max_abs_q.iter().any(|q| *q > DIVERGED_Q_RAD)
            || self.max_abs_qd.iter().any(|qd| *qd > DIVERGED_QD_RAD_S);
        RunSummary {
            max_abs_error_after_0p5s_rad: errors.then(|| self.max_abs_error.to_vec()),
            rms_error_after_0p5s_rad: errors.then(|| {
                self.sum_sq_error
                    .iter()
                    .map(|s| (s / self.window_rows as f64).sqrt())
                    .collect()
            }),
            peak_abs_torque_nm: self.peak_torque.to_vec(),
            friction_energy_j: friction_work.as_slice().to_vec(),
            final_q: self.last.map_or(vec![], |r| r.q.as_slice().to_vec()),
            final_qd: self.last.map_or(vec![], |r| r.qd.as_slice().to_vec()),
            max_abs_q_rad: self.max_abs_q.to_vec(),
            max_abs_qd_rad_s: self.max_abs_qd.to_vec(),
            state_finite: self.state_finite,
            diverged,
            faults: *faults,
        }
    }
}

/// The whole `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct SimSummary {
    pub scenario: String,
    pub duration_s: f64,
    pub period_s: f64,
    /// The quasi-physical plant.
    pub plant: RunSummary,
    /// The ideal mathematical model under the same controller, when compared.
    pub ideal_model: Option<RunSummary>,
    /// Per joint max |q_plant - q_ideal| over the run, rad.
    pub max_abs_plant_minus_ideal_q_rad: Option<Vec<f64>>,
    /// Wall-clock time of the plant run, s, and simulated seconds per wall second.
    pub wall_time_s: f64,
    pub real_time_factor: f64,
    /// The time of the last row written when SIGINT or SIGTERM stopped the run, s (None: it
    /// ran to its end). The files and this summary hold the rows up to it.
    pub interrupted_at_s: Option<f64>,
}

fn row(label: &str, values: &[f64], fmt: &dyn Fn(f64) -> String) -> String {
    let cells: Vec<String> = values.iter().map(|v| format!("{:>10}", fmt(*v))).collect();
    format!("{label:<28}{}", cells.join(""))
}

impl SimSummary {
    /// A human-readable table, one column per joint.
    pub fn table(&self) -> String {
        let n = self.plant.peak_abs_torque_nm.len();
        let sci = |v: f64| format!("{v:.2e}");
        let mut lines = vec![format!(
            "{:<28}{}",
            "",
            (1..=n)
                .map(|i| format!("{:>10}", format!("joint {i}")))
                .collect::<String>()
        )];
        let mut run_rows = |label: &str, s: &RunSummary| {
            if let Some(e) = &s.max_abs_error_after_0p5s_rad {
                lines.push(row(&format!("{label} max|e| t>=0.5 s [rad]"), e, &sci));
            }
            if let Some(e) = &s.rms_error_after_0p5s_rad {
                lines.push(row(&format!("{label} rms e [rad]"), e, &sci));
            }
            lines.push(row(
                &format!("{label} peak |tau| [N m]"),
                &s.peak_abs_torque_nm,
                &sci,
            ));
            lines.push(row(
                &format!("{label} friction work [J]"),
                &s.friction_energy_j,
                &sci,
            ));
        };
        run_rows("plant", &self.plant);
        if let Some(ideal) = &self.ideal_model {
            run_rows("ideal", ideal);
        }
        if let Some(d) = &self.max_abs_plant_minus_ideal_q_rad {
            lines.push(row("max|q_plant - q_ideal| [rad]", d, &sci));
        }
        let f = &self.plant.faults;
        lines.push(format!(
            "faults: non-finite torque {}, out-of-range torque {}, saturated periods {}, velocity-limited {}, end-stop {}, friction solver unconverged {}, state resets {}",
            f.non_finite_torque,
            f.out_of_range_torque,
            f.saturated_periods,
            f.velocity_limited_periods,
            f.end_stop_periods,
            f.friction_solver_unconverged,
            f.state_resets
        ));
        lines.push(match self.interrupted_at_s {
            None => format!(
                "{} s simulated in {:.3} s wall ({:.0}x real time)",
                self.duration_s, self.wall_time_s, self.real_time_factor
            ),
            Some(t) => format!(
                "interrupted: {t:.3} of {} s simulated in {:.3} s wall ({:.0}x real time)",
                self.duration_s, self.wall_time_s, self.real_time_factor
            ),
        });
        lines.join("\n")
    }
}
