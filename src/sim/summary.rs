//! `summary.json` and the table printed at the end of `armhil sim`.

use serde::Serialize;

use super::run::RunRecord;
use crate::plant::FaultCounters;

/// Start of the window over which tracking errors are summarised, s (after the initial
/// transient from rest).
pub const ERROR_WINDOW_START_S: f64 = 0.5;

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
    pub faults: FaultCounters,
}

impl RunSummary {
    pub fn of<const N: usize>(record: &RunRecord<N>) -> Self {
        let window: Vec<_> = record
            .rows
            .iter()
            .filter(|r| r.t >= ERROR_WINDOW_START_S - 1e-12)
            .collect();
        let has_reference = record.rows.first().is_some_and(|r| r.desired.is_some());
        let errors = |f: &dyn Fn(&[f64]) -> f64| -> Option<Vec<f64>> {
            (has_reference && !window.is_empty()).then(|| {
                (0..N)
                    .map(|i| {
                        let e: Vec<f64> = window
                            .iter()
                            .map(|r| r.desired.map_or(0.0, |d| d.q[i] - r.q[i]))
                            .collect();
                        f(&e)
                    })
                    .collect()
            })
        };
        let last = record.rows.last();
        RunSummary {
            max_abs_error_after_0p5s_rad: errors(&|e| {
                e.iter().fold(0.0_f64, |m, x| m.max(x.abs()))
            }),
            rms_error_after_0p5s_rad: errors(&|e| {
                (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt()
            }),
            peak_abs_torque_nm: (0..N)
                .map(|i| {
                    record
                        .rows
                        .iter()
                        .fold(0.0_f64, |m, r| m.max(r.tau[i].abs()))
                })
                .collect(),
            friction_energy_j: record.friction_work.as_slice().to_vec(),
            final_q: last.map_or(vec![], |r| r.q.as_slice().to_vec()),
            final_qd: last.map_or(vec![], |r| r.qd.as_slice().to_vec()),
            faults: record.faults,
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
        lines.push(format!(
            "{} s simulated in {:.3} s wall ({:.0}x real time)",
            self.duration_s, self.wall_time_s, self.real_time_factor
        ));
        lines.join("\n")
    }
}
