//! The paper's section 4 reproduced offline: frictionless runs match the Pinocchio reference
//! trajectories; with friction the paper's conclusions hold, with the factors measured here.

mod common;

use std::path::{Path, PathBuf};

use armhil::record::{RunRecord, RunSummary};
use armhil::{scenario, sim};
use common::read_trajectory_csv;

fn scenario_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("configs/scenarios")
        .join(format!("{name}.toml"))
}

/// Runs a scenario; returns the plant record and, if compared, the ideal model's.
fn run(name: &str) -> (RunRecord<6>, Option<RunRecord<6>>) {
    let mut setup = scenario::load::<6>(&scenario_path(name)).expect("scenario loads");
    let plant = sim::simulate(
        &mut setup.plant,
        &mut setup.controller,
        &setup.settings,
        &mut |_| {},
    );
    let ideal = setup
        .ideal_plant
        .as_mut()
        .map(|p| sim::simulate(p, &mut setup.controller, &setup.settings, &mut |_| {}));
    (plant, ideal)
}

/// Max |q_sim - q_ref| per joint against a reference CSV, and the same relative to |q_ref|.
fn compare_with_reference(record: &RunRecord<6>, file: &str) -> ([f64; 6], [f64; 6]) {
    let reference = read_trajectory_csv(&common::reference_dir().join(file)).unwrap();
    assert_eq!(reference.rows.len(), record.rows.len(), "row count");
    let mut abs = [0.0_f64; 6];
    let mut rel = [0.0_f64; 6];
    for j in 0..6 {
        let col = reference.column(&format!("q{}", j + 1)).unwrap();
        let t_col = reference.column("t").unwrap();
        for (row, r) in record.rows.iter().zip(&reference.rows) {
            assert!((row.t - r[t_col]).abs() < 1e-12);
            let d = (row.q[j] - r[col]).abs();
            abs[j] = abs[j].max(d);
            rel[j] = rel[j].max(d / r[col].abs().max(1.0));
        }
    }
    (abs, rel)
}

fn max_tau_difference(record: &RunRecord<6>, file: &str) -> f64 {
    let reference = read_trajectory_csv(&common::reference_dir().join(file)).unwrap();
    let mut worst = 0.0_f64;
    for j in 0..6 {
        let col = reference.column(&format!("tau{}", j + 1)).unwrap();
        for (row, r) in record.rows.iter().zip(&reference.rows) {
            worst = worst.max((row.tau[j] - r[col]).abs() / r[col].abs().max(1.0));
        }
    }
    worst
}

#[test]
fn frictionless_ctc_zero_order_hold_matches_reference() {
    let (record, _) = run("ctc_ideal");
    let (abs, _) = compare_with_reference(&record, "traj_c_ctc_discrete_zoh.csv");
    eprintln!("ctc zoh: max |dq| per joint {abs:?}");
    assert!(abs.iter().all(|&e| e <= 1e-6), "{abs:?}");
    assert!(max_tau_difference(&record, "traj_c_ctc_discrete_zoh.csv") <= 1e-5);
}

#[test]
fn frictionless_ctc_one_sample_delay_matches_reference() {
    let (record, _) = run("ctc_ideal_delay1");
    let (abs, _) = compare_with_reference(&record, "traj_c_ctc_discrete_zoh_delay1.csv");
    eprintln!("ctc delay1: max |dq| per joint {abs:?}");
    assert!(abs.iter().all(|&e| e <= 1e-6), "{abs:?}");
    assert!(max_tau_difference(&record, "traj_c_ctc_discrete_zoh_delay1.csv") <= 1e-5);
}

#[test]
fn open_loop_profile_matches_reference() {
    let (record, _) = run("open_loop_ideal");
    let (abs, rel) = compare_with_reference(&record, "traj_a_open_loop.csv");
    eprintln!("open loop: max |dq| {abs:?}, relative {rel:?}");
    assert!(abs[..5].iter().all(|&e| e <= 1e-6), "{abs:?}");
    assert!(rel[5] <= 1e-9, "joint 6 relative error {}", rel[5]);
}

#[test]
fn with_friction_open_loop_model_and_plant_diverge() {
    // Fig. 6: under the same open-loop torque the plant with friction leaves the ideal model.
    let (plant, ideal) = run("open_loop_friction");
    let ideal = ideal.expect("scenario compares with the ideal model");
    let mut divergence = [0.0_f64; 6];
    for (a, b) in plant.rows.iter().zip(&ideal.rows) {
        for j in 0..6 {
            divergence[j] = divergence[j].max((a.q[j] - b.q[j]).abs());
        }
    }
    eprintln!("open loop plant vs ideal: max |dq| {divergence:?}");
    // Measured: [1.10, 1.55, 1.67, 4.59, 36.0, 991] rad. The bounds leave room for
    // integration-level changes, not for the effect to vanish.
    for (j, bound) in [0.5, 0.5, 0.5, 2.0, 10.0, 300.0].iter().enumerate() {
        assert!(
            divergence[j] > *bound,
            "joint {}: {} <= {bound}",
            j + 1,
            divergence[j]
        );
    }
    assert!(plant.friction_work.iter().all(|&w| w > 0.0));
    assert!(plant.faults.is_clean(), "{:?}", plant.faults);
}

#[test]
fn with_friction_computed_torque_tracking_error_grows_clearly() {
    // Fig. 10: the controller's model has no friction; on the plant it tracks worse.
    let (plant, ideal) = run("ctc_friction");
    let ideal = ideal.unwrap();
    let p = RunSummary::of(&plant).max_abs_error_after_0p5s_rad.unwrap();
    let i = RunSummary::of(&ideal).max_abs_error_after_0p5s_rad.unwrap();
    let factors: Vec<f64> = p.iter().zip(&i).map(|(a, b)| a / b).collect();
    eprintln!("ctc max |e| after 0.5 s: plant {p:?}, ideal {i:?}, factors {factors:?}");
    // Ideal model: the reference's discrete-ZOH figures (8.7e-3 rad on joint 1).
    assert!((i[0] - 8.7e-3).abs() < 1e-4);
    // Measured factors: 16.5, 9.2, 5.7, 9.6, 16.0, 5.6. Asserted: at least 4 on every joint.
    assert!(factors.iter().all(|&f| f >= 4.0), "{factors:?}");
    assert!(plant.faults.is_clean());
}

#[test]
fn the_reference_ideal_figures_are_reproduced_in_the_summary() {
    let (record, _) = run("ctc_ideal");
    let s = RunSummary::of(&record);
    let expected = [8.7e-3, 4.0e-3, 4.8e-3, 4.0e-3, 2.9e-3, 4.3e-3];
    for (got, want) in s.max_abs_error_after_0p5s_rad.unwrap().iter().zip(expected) {
        assert!((got - want).abs() < 0.06 * want, "{got} vs {want}");
    }
}
