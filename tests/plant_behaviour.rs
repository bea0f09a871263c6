//! The plant's own guarantees: convergence under substep halving with stiff friction,
//! friction that never does positive work, bad torques that never corrupt the state, and the
//! drive limits, end stops and sensor model.

mod common;

use std::path::Path;

use armhil::control::Controller;
use armhil::dynamics::{self, JointVector, Workspace};
use armhil::model::{FrictionParams, RobotModel};
use armhil::plant::{
    implicit_friction_update, EndStops, Integrator, NonFiniteTorque, OutOfRangeTorque, Plant,
    PlantOptions, SensorOptions,
};
use armhil::rng::Rng;
use armhil::scenario::Scenario;
use armhil::sim;

fn scenario(name: &str) -> Scenario {
    Scenario::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("configs/scenarios/{name}.toml")),
    )
    .unwrap()
}

/// q(t) of a scenario run with `substeps` per period (plant only).
fn trajectory(name: &str, substeps: u32, integrator: Integrator) -> Vec<JointVector<6>> {
    let mut sc = scenario(name);
    sc.plant.substeps = substeps;
    sc.plant.integrator = integrator;
    positions(&sc)
}

/// The plant's run of a scenario on the IRB 120 (no ideal twin).
fn plant_run(sc: &Scenario) -> armhil::record::RunRecord<6> {
    let mut sc = sc.clone();
    sc.compare_with_ideal = false;
    let mut setup = armhil::scenario::build::<6>(&sc, common::irb120()).unwrap();
    sim::simulate(
        &mut setup.plant,
        &mut setup.controller,
        &setup.settings,
        &mut |_| {},
    )
}

/// q(t) of a scenario's plant run; the run must be free of faults.
fn positions(sc: &Scenario) -> Vec<JointVector<6>> {
    let record = plant_run(sc);
    assert!(record.faults.is_clean(), "{:?}", record.faults);
    record.rows.iter().map(|r| r.q).collect()
}

fn max_difference(a: &[JointVector<6>], b: &[JointVector<6>]) -> [f64; 6] {
    let mut worst = [0.0_f64; 6];
    for (x, y) in a.iter().zip(b) {
        for j in 0..6 {
            worst[j] = worst[j].max((x[j] - y[j]).abs());
        }
    }
    worst
}

#[test]
fn friction_run_converges_when_the_substep_is_halved() {
    // Stated bound: with friction, halving the substep from 1 ms to 0.5 ms changes the
    // computed-torque trajectory by less than 5e-4 rad on every joint, and each further
    // halving roughly halves the change (first order: the friction update is backward Euler).
    // Measured: 1 vs 2 substeps [1.6e-4, 1.3e-4, 8.1e-5, 1.1e-4, 2.1e-4, 1.6e-4] rad;
    // 4 vs 8 [3.6e-5, 2.4e-5, 1.4e-5, 2.4e-5, 4.4e-5, 2.7e-5].
    let runs: Vec<_> = [1, 2, 4, 8]
        .iter()
        .map(|&n| trajectory("ctc_friction", n, Integrator::Rk4))
        .collect();
    let d12 = max_difference(&runs[0], &runs[1]);
    let d48 = max_difference(&runs[2], &runs[3]);
    eprintln!("1 vs 2 substeps {d12:?}; 4 vs 8 {d48:?}");
    assert!(d12.iter().all(|&d| d < 5e-4), "{d12:?}");
    assert!(d48.iter().all(|&d| d < 1e-4), "{d48:?}");
    assert!(
        d48.iter().zip(&d12).all(|(a, b)| a < b),
        "changes must shrink"
    );
}

#[test]
fn semi_implicit_euler_converges_to_rk4() {
    let reference = trajectory("ctc_friction", 16, Integrator::Rk4);
    let coarse = max_difference(
        &trajectory("ctc_friction", 4, Integrator::SemiImplicitEuler),
        &reference,
    );
    let fine = max_difference(
        &trajectory("ctc_friction", 32, Integrator::SemiImplicitEuler),
        &reference,
    );
    eprintln!("semi-implicit Euler vs RK4: 4 substeps {coarse:?}, 32 substeps {fine:?}");
    assert!(fine.iter().all(|&d| d < 2e-3), "{fine:?}");
    assert!(fine.iter().zip(&coarse).all(|(f, c)| f < c));
}

fn simscape_default_friction(model: &mut RobotModel<6>) {
    // Simscape's rotational-friction defaults: slope ~2e3 N m s/rad at zero velocity,
    // on every joint including the 4e-6 kg m² flange.
    for j in model.joints.iter_mut() {
        j.friction = FrictionParams {
            breakaway_torque: 25.0,
            coulomb_torque: 20.0,
            viscous_coefficient: 1e-3,
            breakaway_velocity: 0.1,
        };
    }
}

#[test]
fn stiff_simscape_friction_stays_stable_and_sticks() {
    let mut model = common::irb120();
    simscape_default_friction(&mut model);
    let mut plant = Plant::new(
        model.clone(),
        PlantOptions::default(),
        1e-3,
        JointVector::zeros(),
        JointVector::zeros(),
    );
    let mut ws = Workspace::new(&model);
    let mut rng = Rng::new(11);
    let mut previous_work = *plant.friction_work();
    for k in 0..2000 {
        // Gravity compensation plus torques well below breakaway: everything must stick.
        let q = plant.state().q;
        let tau =
            dynamics::gravity(&model, &mut ws, &q) + common::random_vector::<6>(&mut rng, 5.0);
        plant.step(&tau);
        let s = plant.state();
        assert!(
            s.q.iter().chain(s.qd.iter()).all(|x| x.is_finite()),
            "step {k}"
        );
        assert!(
            s.qd.amax() < 0.05,
            "step {k}: creeping at {} rad/s",
            s.qd.amax()
        );
        let work = *plant.friction_work();
        assert!(
            (work - previous_work).iter().all(|&w| w >= 0.0),
            "friction did positive work"
        );
        previous_work = work;
    }
    assert!(
        plant.state().q.amax() < 0.02,
        "arm drifted to {}",
        plant.state().q
    );
    assert_eq!(plant.faults().friction_solver_unconverged, 0);
    // Above breakaway the joint slides.
    let q = plant.state().q;
    let mut tau = dynamics::gravity(&model, &mut ws, &q);
    tau[0] += 60.0;
    for _ in 0..200 {
        plant.step(&tau);
    }
    assert!(
        plant.state().qd[0] > 1.0,
        "joint 1 did not break away: {}",
        plant.state().qd[0]
    );
}

#[test]
fn implicit_friction_update_dissipates_and_converges_on_random_states() {
    let mut model = common::irb120();
    let mut ws = Workspace::new(&model);
    let mut rng = Rng::new(12);
    for round in 0..4000 {
        if round == 2000 {
            simscape_default_friction(&mut model);
        }
        let q = common::random_vector::<6>(&mut rng, 3.0);
        let scale = [1e-3, 1e-2, 0.1, 1.0, 10.0][round % 5];
        let omega = common::random_vector::<6>(&mut rng, scale);
        let mass = *dynamics::crba(&model, &mut ws, &q);
        let k = [2.5e-4, 5e-4, 1e-3][round % 3];
        let update = implicit_friction_update(&model, &mass, &omega, k);
        assert!(update.converged, "round {round}: {omega}");
        assert!(update.work.iter().all(|&w| w >= 0.0));
        let before = 0.5 * omega.dot(&(mass * omega));
        let after = 0.5 * update.velocity.dot(&(mass * update.velocity));
        assert!(
            after <= before * (1.0 + 1e-12),
            "kinetic energy grew: {before} -> {after}"
        );
        // The result solves the backward-Euler equation.
        let mut r = mass * (update.velocity - omega);
        for i in 0..6 {
            r[i] += k * armhil::friction::friction_torque(
                &model.joints[i].friction,
                update.velocity[i],
            );
        }
        for i in 0..6 {
            assert!(
                r[i].abs() <= 1e-9 * (mass[(i, i)] + k * 2e3) * (1.0 + omega.amax()),
                "residual {r}"
            );
        }
    }
}

fn plant_with(options: PlantOptions) -> Plant<6> {
    Plant::new(
        common::irb120(),
        options,
        1e-3,
        JointVector::zeros(),
        JointVector::zeros(),
    )
}

#[test]
fn non_finite_torque_is_counted_and_never_reaches_the_state() {
    for policy in [NonFiniteTorque::HoldLast, NonFiniteTorque::Zero] {
        let mut plant = plant_with(PlantOptions {
            non_finite_torque: policy,
            ..PlantOptions::default()
        });
        let good = JointVector::<6>::from([1.0, 30.0, 10.0, 0.1, 0.1, 0.0]);
        plant.step(&good);
        let mut bad = good;
        bad[1] = f64::NAN;
        bad[3] = f64::INFINITY;
        for _ in 0..10 {
            plant.step(&bad);
        }
        let s = plant.state();
        assert!(s.q.iter().chain(s.qd.iter()).all(|x| x.is_finite()));
        assert_eq!(plant.faults().non_finite_torque, 20);
        let applied = plant.applied_command();
        let expected = match policy {
            NonFiniteTorque::HoldLast => good[1],
            NonFiniteTorque::Zero => 0.0,
        };
        assert_eq!(applied[1], expected);
        assert_eq!(applied[0], good[0]);
        let last = plant.faults().last_bad_torque.unwrap();
        assert_eq!(last.joint, 3);
        assert!(last.value.is_infinite());
    }
}

#[test]
fn out_of_range_torque_is_clamped_or_rejected_per_config() {
    for (policy, expected) in [
        (OutOfRangeTorque::Clamp, 500.0),
        (OutOfRangeTorque::Reject, 3.0),
    ] {
        let mut plant = plant_with(PlantOptions {
            max_command_torque: 500.0,
            out_of_range_torque: policy,
            ..PlantOptions::default()
        });
        plant.step(&JointVector::<6>::from([3.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
        plant.step(&JointVector::<6>::from([1e9, 0.0, 0.0, 0.0, 0.0, 0.0]));
        assert_eq!(plant.applied_command()[0], expected);
        assert_eq!(plant.faults().out_of_range_torque, 1);
        assert!(plant.state().q.iter().all(|x| x.is_finite()));
    }
}

#[test]
fn saturation_and_velocity_limits_act_and_are_counted() {
    let model = common::irb120();
    let mut plant = plant_with(PlantOptions {
        friction: false,
        saturation: true,
        velocity_limits: true,
        ..PlantOptions::default()
    });
    // 1000 N m on joint 1 would be far above its 120 N m limit; the arm must speed up as if
    // driven by 120 N m, then stop accelerating at the 250 deg/s velocity limit.
    let mut ws = Workspace::new(&model);
    for _ in 0..3000 {
        let q = plant.state().q;
        let mut tau = dynamics::gravity(&model, &mut ws, &q);
        tau[0] = 1000.0;
        plant.step(&tau);
    }
    assert!(plant.faults().saturated_periods > 0);
    assert!(plant.faults().velocity_limited_periods > 0);
    let limit = model.joints[0].velocity_limit;
    assert!(
        plant.state().qd[0] <= limit * 1.05,
        "{} vs limit {limit}",
        plant.state().qd[0]
    );
    assert!(plant.state().qd[0] >= limit * 0.9);
}

#[test]
fn end_stops_hold_a_joint_near_its_limit() {
    let model = common::irb120();
    let mut plant = plant_with(PlantOptions {
        friction: true,
        end_stops: Some(EndStops::default()),
        ..PlantOptions::default()
    });
    let mut ws = Workspace::new(&model);
    for _ in 0..3000 {
        let q = plant.state().q;
        let mut tau = dynamics::gravity(&model, &mut ws, &q);
        tau[3] = 2.0; // joint 4 pushed into its +160 deg stop
        plant.step(&tau);
    }
    let upper = model.joints[3].position_limits[1];
    let q4 = plant.state().q[3];
    assert!(
        q4 > upper && q4 < upper + 0.05,
        "joint 4 at {q4} rad, stop at {upper}"
    );
    assert!(plant.state().qd[3].abs() < 1e-3);
    assert!(plant.faults().end_stop_periods > 1000);
}

#[test]
fn encoder_quantization_and_seeded_noise() {
    let counts = 4096;
    let options = PlantOptions {
        sensor: SensorOptions {
            counts_per_rev: counts,
            position_noise_std: 0.0,
            velocity_noise_std: 0.0,
            seed: 1,
        },
        ..PlantOptions::default()
    };
    let mut plant = plant_with(options);
    let tau = JointVector::<6>::from([5.0, 40.0, 10.0, 0.2, 0.1, 0.0]);
    let step = std::f64::consts::TAU / counts as f64;
    for _ in 0..50 {
        plant.step(&tau);
        let (q, _) = plant.measured();
        for x in q.iter() {
            assert!(
                ((x / step) - (x / step).round()).abs() < 1e-9,
                "{x} not on the encoder grid"
            );
        }
        assert!((q - plant.state().q).amax() <= step / 2.0 + 1e-12);
    }
    let noisy = |seed| {
        let mut p = plant_with(PlantOptions {
            sensor: SensorOptions {
                counts_per_rev: 0,
                position_noise_std: 1e-3,
                velocity_noise_std: 1e-2,
                seed,
            },
            ..PlantOptions::default()
        });
        let mut out = Vec::new();
        for _ in 0..200 {
            p.step(&tau);
            out.push(p.measured().0 - p.state().q);
        }
        out
    };
    let (a, b, c) = (noisy(5), noisy(5), noisy(6));
    assert_eq!(a, b, "equal seeds give equal noise");
    assert_ne!(a, c);
    let std = (a.iter().map(|v| v.norm_squared()).sum::<f64>() / (a.len() * 6) as f64).sqrt();
    assert!((std - 1e-3).abs() < 2e-4, "noise std {std}");
}

#[test]
fn reset_restarts_the_run_exactly() {
    let mut plant = plant_with(PlantOptions::default());
    let tau = JointVector::<6>::from([5.0, 40.0, 10.0, 0.2, 0.1, 0.001]);
    let run = |p: &mut Plant<6>| {
        (0..300)
            .map(|_| {
                p.step(&tau);
                p.state().q
            })
            .collect::<Vec<_>>()
    };
    let first = run(&mut plant);
    plant.reset();
    assert_eq!(first, run(&mut plant));
}

#[test]
fn controller_model_mismatch_changes_tracking() {
    let exact = trajectory("ctc_ideal", 1, Integrator::Rk4);
    let mut sc = scenario("ctc_ideal");
    if let armhil::scenario::ControllerConfig::ComputedTorque { mismatch, .. } = &mut sc.controller
    {
        mismatch.mass = Some(vec![1.2; 6]);
    }
    let mismatched = positions(&sc);
    let d = max_difference(&exact, &mismatched);
    assert!(d[1] > 1e-3, "a 20 % mass error must show: {d:?}");
}

/// Holding q = 0 from rest on the frictionless IRB 120 with a controller given as a scenario
/// table; returns the run's largest |q| per joint and whether its state stayed finite.
fn hold_at_zero(controller: &str) -> ([f64; 6], bool) {
    let text = format!(
        "name = \"hold\"\nduration_s = 1.0\n[controller]\n{controller}\n\
         trajectory = {{ kind = \"waypoints\", times_s = [0.0, 1.0], positions = [[0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0]] }}\n"
    );
    let record = plant_run(&Scenario::parse(&text, Path::new("hold.toml")).unwrap());
    let mut worst = [0.0_f64; 6];
    for row in &record.rows {
        for j in 0..6 {
            worst[j] = worst[j].max(row.q[j].abs());
        }
    }
    (worst, record.faults.is_clean())
}

/// docs/external-controllers.md, "Gains that are stable at 1 kHz": a joint-space PD with equal
/// gains diverges on the light wrist (M66 ~ 4e-6 kg m^2, Kd h / M66 ~ 1e4); computed torque
/// with the same error dynamics on every joint holds the arm.
#[test]
fn equal_pd_gains_diverge_on_the_wrist_and_computed_torque_holds() {
    let (pd, pd_clean) = hold_at_zero(
        "kind = \"pd_gravity\"\nkp = [400.0, 400.0, 400.0, 400.0, 400.0, 400.0]\n\
         kd = [40.0, 40.0, 40.0, 40.0, 40.0, 40.0]",
    );
    assert!(
        !pd_clean || pd[5] > 10.0,
        "equal gains stayed stable on joint 6: max |q| {pd:?}"
    );
    eprintln!("equal PD gains: max |q| {pd:?}, state clean: {pd_clean}");
    let (ct, ct_clean) =
        hold_at_zero("kind = \"computed_torque\"\nomega_n = [10.0, 10.0, 10.0, 10.0, 10.0, 10.0]");
    assert!(ct_clean, "computed torque: plant faults");
    assert!(
        ct.iter().all(|q| *q < 1e-6),
        "computed torque let the arm move: {ct:?}"
    );
}

/// A continuous-time torque input that remembers when it was evaluated.
struct CountingInput(Vec<f64>);

impl armhil::plant::TorqueInput<6> for CountingInput {
    fn torque(&mut self, t: f64, q: &JointVector<6>, _qd: &JointVector<6>) -> JointVector<6> {
        self.0.push(t);
        q.map(|x| -x) + JointVector::<6>::repeat(0.5)
    }
}

#[test]
fn a_continuous_input_is_evaluated_once_per_integrator_stage() {
    let h = 1e-3;
    for (integrator, substeps, stage_offsets) in [
        (Integrator::SemiImplicitEuler, 1, vec![0.0]),
        (
            Integrator::SemiImplicitEuler,
            3,
            vec![0.0, 1.0 / 3.0, 2.0 / 3.0],
        ),
        (Integrator::Rk4, 1, vec![0.0, 0.5, 0.5, 1.0]),
        (
            Integrator::Rk4,
            2,
            vec![0.0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1.0],
        ),
    ] {
        let mut plant = plant_with(PlantOptions {
            integrator,
            substeps,
            ..PlantOptions::ideal()
        });
        let mut input = CountingInput(Vec::new());
        plant.step_with(&mut input);
        let q1 = plant.state().q;
        plant.step_with(&mut input);
        // The period's first evaluation is also what it reports as applied.
        assert_eq!(
            *plant.applied_command(),
            q1.map(|x| -x) + JointVector::<6>::repeat(0.5)
        );
        let expected: Vec<f64> = [0.0, h]
            .iter()
            .flat_map(|t0| stage_offsets.iter().map(move |f| t0 + f * h))
            .collect();
        assert_eq!(input.0.len(), expected.len(), "{integrator:?} x{substeps}");
        for (t, e) in input.0.iter().zip(&expected) {
            assert!(
                (t - e).abs() < 1e-15,
                "{integrator:?} x{substeps}: {t} vs {e}"
            );
        }
    }
}

/// Torques of the paper's computed-torque run on the plant with friction (stick and slip on
/// every joint), recorded once.
fn paper_torques(steps: usize) -> Vec<JointVector<6>> {
    let mut setup =
        armhil::scenario::build::<6>(&scenario("ctc_friction"), common::irb120()).unwrap();
    let mut plant = plant_with(PlantOptions::default());
    (0..steps)
        .map(|k| {
            let (q, qd) = *plant.measured();
            let tau = setup.controller.update(k as f64 * 1e-3, &q, &qd);
            plant.step(&tau);
            tau
        })
        .collect()
}

#[test]
fn a_step_prepared_while_waiting_is_bit_identical_to_one_that_is_not() {
    let torques = paper_torques(1500);
    for (substeps, end_stops) in [(1, None), (2, Some(EndStops::default()))] {
        let options = PlantOptions {
            substeps,
            end_stops,
            ..PlantOptions::default()
        };
        let (mut plain, mut prepared) = (plant_with(options), plant_with(options));
        for (k, tau) in torques.iter().enumerate() {
            // As the HIL plant does: prepare between publishing a state and its torque, once
            // in a while twice, or before a braked period (what it prepared is stale then).
            prepared.prepare();
            if k % 97 == 3 {
                prepared.prepare();
            }
            if k % 389 == 11 {
                plain.step_braked();
                prepared.step_braked();
            }
            plain.step(tau);
            prepared.step(tau);
            let (a, b) = (plain.state(), prepared.state());
            let bits = |s: &armhil::plant::PlantState<6>| {
                s.q.iter()
                    .chain(s.qd.iter())
                    .map(|x| x.to_bits())
                    .collect::<Vec<_>>()
            };
            assert_eq!(bits(a), bits(b), "substeps {substeps}, step {k}");
        }
        assert!(plain.faults().is_clean(), "{:?}", plain.faults());
        assert_eq!(plain.friction_work(), prepared.friction_work());
    }
}
