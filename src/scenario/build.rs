//! Building the plant, the controller and the run settings of a scenario for an `N`-joint model.

use super::{ControllerConfig, Mismatch, Scenario, TrajectoryConfig};
use crate::config::{self, ConfigError, FieldError};
use crate::control::{
    BuiltinController, ComputedTorque, ComputedTorqueGains, Delayed, MathematicalModel,
    OpenLoopProfile, OpenLoopTorque, PdGains, PdGravity, Trajectory,
};
use crate::dynamics::JointVector;
use crate::model::RobotModel;
use crate::plant::{Plant, PlantOptions};

/// How the loop between plant and controller runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopSettings {
    /// Simulated time, s.
    pub duration_s: f64,
    /// Control period, s.
    pub period_s: f64,
    /// Evaluate the controller inside the integrator (open-loop profiles only).
    pub continuous: bool,
}

impl LoopSettings {
    /// Number of periods simulated.
    pub fn steps(&self) -> usize {
        (self.duration_s / self.period_s).round() as usize
    }
}

/// Everything a run needs, built from a scenario.
pub struct SimSetup<const N: usize> {
    pub name: String,
    pub plant: Plant<N>,
    /// The rigid-body-only twin when the scenario compares with the ideal model.
    pub ideal_plant: Option<Plant<N>>,
    /// The scenario's controller, with its command delay (`controller.delay_samples`).
    pub controller: Delayed<BuiltinController<N>, N>,
    pub settings: LoopSettings,
}

/// What the HIL plant process needs: the plant and, for the recording's `q_des` and `e`
/// columns, the trajectory the scenario's controller tracks.
pub struct PlantSide<const N: usize> {
    pub name: String,
    pub plant: Plant<N>,
    pub reference: Option<Trajectory<N>>,
    pub settings: LoopSettings,
}

impl<const N: usize> SimSetup<N> {
    /// The plant process's share (the controller runs in another process).
    pub fn into_plant_side(self) -> PlantSide<N> {
        PlantSide {
            name: self.name,
            plant: self.plant,
            reference: self.controller.inner().reference().cloned(),
            settings: self.settings,
        }
    }
}

fn vector<const N: usize>(field: &str, values: &[f64]) -> Result<JointVector<N>, FieldError> {
    Ok(JointVector::<N>::from_column_slice(&config::joint_array(
        field, values, N,
    )?))
}

fn positive_vector<const N: usize>(
    field: &str,
    values: &[f64],
) -> Result<JointVector<N>, FieldError> {
    Ok(JointVector::<N>::from_column_slice(
        &config::positive_joint_array(field, values, N)?,
    ))
}

fn factors<const N: usize>(field: &str, values: &Option<Vec<f64>>) -> Result<[f64; N], FieldError> {
    match values {
        None => Ok([1.0; N]),
        Some(v) => Ok(positive_vector::<N>(field, v)?.into()),
    }
}

fn controller_model<const N: usize>(
    plant_model: &RobotModel<N>,
    mismatch: &Mismatch,
    formulation: crate::control::Formulation,
) -> Result<MathematicalModel<N>, FieldError> {
    let model = plant_model.with_scaled_links(
        factors::<N>("controller.mismatch.mass", &mismatch.mass)?,
        factors::<N>("controller.mismatch.com", &mismatch.com)?,
        factors::<N>("controller.mismatch.inertia", &mismatch.inertia)?,
    );
    Ok(MathematicalModel::new(model, formulation))
}

fn trajectory<const N: usize>(t: &TrajectoryConfig) -> Result<Trajectory<N>, FieldError> {
    let field = |name: &str| format!("controller.trajectory.{name}");
    match t {
        TrajectoryConfig::PaperEq24 => {
            if N != 6 {
                return Err(FieldError::new(
                    field("kind"),
                    "paper_eq24",
                    "eq. 24 is defined for 6 joints",
                ));
            }
            Ok(Trajectory::paper_eq24())
        }
        TrajectoryConfig::Sinusoid {
            amplitude,
            frequency_hz,
            phase_rad,
            offset,
        } => Ok(Trajectory::Sinusoid {
            amplitude: vector(&field("amplitude"), amplitude)?,
            frequency_hz: vector(&field("frequency_hz"), frequency_hz)?,
            phase_rad: phase_rad
                .as_ref()
                .map_or(Ok(JointVector::<N>::zeros()), |p| {
                    vector(&field("phase_rad"), p)
                })?,
            offset: offset.as_ref().map_or(Ok(JointVector::<N>::zeros()), |o| {
                vector(&field("offset"), o)
            })?,
        }),
        TrajectoryConfig::Waypoints { times_s, positions } => {
            if times_s.len() < 2 || times_s.len() != positions.len() {
                return Err(FieldError::new(
                    field("times_s"),
                    times_s,
                    format!(
                        "need at least 2 times, one per waypoint ({} positions)",
                        positions.len()
                    ),
                ));
            }
            if times_s.iter().any(|t| !t.is_finite()) || times_s.windows(2).any(|w| w[1] <= w[0]) {
                return Err(FieldError::new(
                    field("times_s"),
                    times_s,
                    "must be finite and strictly increasing",
                ));
            }
            let positions = positions
                .iter()
                .enumerate()
                .map(|(k, p)| vector(&format!("{}[{k}]", field("positions")), p))
                .collect::<Result<_, _>>()?;
            Ok(Trajectory::Waypoints {
                times_s: times_s.clone(),
                positions,
            })
        }
    }
}

/// The reference must stay within the plant's joint limits: `offset ± |A|` for a sinusoid,
/// every waypoint (quintic rest-to-rest segments do not overshoot them).
fn check_within_limits<const N: usize>(
    reference: &Trajectory<N>,
    model: &RobotModel<N>,
) -> Result<(), FieldError> {
    let check = |field: &str, i: usize, low: f64, high: f64| {
        let [lower, upper] = model.joints[i].position_limits;
        if low < lower || high > upper {
            return Err(FieldError::new(
                format!("controller.trajectory.{field}"),
                [low, high],
                format!(
                    "joint {} ('{}') would leave its limits [{lower}, {upper}] rad",
                    i + 1,
                    model.joints[i].name
                ),
            ));
        }
        Ok(())
    };
    match reference {
        Trajectory::Sinusoid {
            amplitude, offset, ..
        } => {
            for i in 0..N {
                let reach = amplitude[i].abs();
                check("amplitude", i, offset[i] - reach, offset[i] + reach)?;
            }
        }
        Trajectory::Waypoints { positions, .. } => {
            for (k, p) in positions.iter().enumerate() {
                for i in 0..N {
                    check(&format!("positions[{k}]"), i, p[i], p[i])?;
                }
            }
        }
    }
    Ok(())
}

fn build_controller<const N: usize>(
    cfg: &ControllerConfig,
    plant_model: &RobotModel<N>,
) -> Result<(Delayed<BuiltinController<N>, N>, bool), FieldError> {
    let (controller, model, delay, continuous) = match cfg {
        ControllerConfig::ComputedTorque {
            omega_n,
            trajectory: t,
            formulation,
            delay_samples,
            mismatch,
        } => {
            let gains = ComputedTorqueGains::from_natural_frequencies(&positive_vector::<N>(
                "controller.omega_n",
                omega_n,
            )?);
            let model = controller_model(plant_model, mismatch, *formulation)?;
            let reference = trajectory(t)?;
            check_within_limits(&reference, plant_model)?;
            (
                BuiltinController::ComputedTorque(ComputedTorque::new(
                    gains,
                    reference,
                    model.clone(),
                )),
                model,
                *delay_samples,
                false,
            )
        }
        ControllerConfig::PdGravity {
            kp,
            kd,
            trajectory: t,
            formulation,
            delay_samples,
            mismatch,
        } => {
            let gains = PdGains {
                kp: JointVector::<N>::from_column_slice(&config::non_negative_joint_array(
                    "controller.kp",
                    kp,
                    N,
                )?),
                kd: JointVector::<N>::from_column_slice(&config::non_negative_joint_array(
                    "controller.kd",
                    kd,
                    N,
                )?),
            };
            let model = controller_model(plant_model, mismatch, *formulation)?;
            let reference = trajectory(t)?;
            check_within_limits(&reference, plant_model)?;
            (
                BuiltinController::PdGravity(PdGravity::new(gains, reference, model.clone())),
                model,
                *delay_samples,
                false,
            )
        }
        ControllerConfig::OpenLoop {
            amplitude,
            frequency_hz,
            gravity_compensation,
            continuous,
            formulation,
            mismatch,
        } => {
            let profile = OpenLoopProfile {
                amplitude: vector("controller.amplitude", amplitude)?,
                frequency_hz: *frequency_hz,
                gravity_compensation: *gravity_compensation,
            };
            let model = controller_model(plant_model, mismatch, *formulation)?;
            (
                BuiltinController::OpenLoop(OpenLoopTorque::new(profile, model.clone())),
                model,
                0,
                *continuous,
            )
        }
    };
    Ok((Delayed::new(controller, delay as usize, model), continuous))
}

/// The scenario's `[plant_model]` changes: armature, friction (replaced, then scaled) and
/// drive limits. Each is validated as it is applied (the error names the field).
fn apply_plant_model<const N: usize>(
    overrides: &super::PlantModelOverrides,
    model: &mut RobotModel<N>,
) -> Result<(), FieldError> {
    let per_joint = |field: &str, values: &Option<Vec<f64>>, positive: bool| {
        values
            .as_ref()
            .map(|v| {
                if positive {
                    config::positive_joint_array(field, v, N)
                } else {
                    config::non_negative_joint_array(field, v, N)
                }
            })
            .transpose()
    };
    if let Some(values) = per_joint("plant_model.armature", &overrides.armature, false)? {
        for (joint, a) in model.joints.iter_mut().zip(values) {
            joint.armature = a;
        }
    }
    if let Some(f) = &overrides.friction {
        let field = |name: &str| format!("plant_model.friction.{name}");
        let breakaway =
            config::non_negative_joint_array(&field("breakaway_torque"), &f.breakaway_torque, N)?;
        let coulomb =
            config::non_negative_joint_array(&field("coulomb_torque"), &f.coulomb_torque, N)?;
        let viscous = config::non_negative_joint_array(
            &field("viscous_coefficient"),
            &f.viscous_coefficient,
            N,
        )?;
        let velocity =
            config::positive_joint_array(&field("breakaway_velocity"), &f.breakaway_velocity, N)?;
        for (i, joint) in model.joints.iter_mut().enumerate() {
            joint.friction = crate::model::FrictionParams {
                breakaway_torque: breakaway[i],
                coulomb_torque: coulomb[i],
                viscous_coefficient: viscous[i],
                breakaway_velocity: velocity[i],
            };
            config::validate::friction(
                &format!("plant_model.friction (joint {})", i + 1),
                &joint.friction,
            )?;
        }
    }
    if let Some(values) = per_joint(
        "plant_model.friction_scale",
        &overrides.friction_scale,
        false,
    )? {
        for (joint, k) in model.joints.iter_mut().zip(values) {
            let f = &mut joint.friction;
            f.breakaway_torque *= k;
            f.coulomb_torque *= k;
            f.viscous_coefficient *= k;
        }
    }
    if let Some(values) = per_joint("plant_model.effort_limit", &overrides.effort_limit, true)? {
        for (joint, e) in model.joints.iter_mut().zip(values) {
            joint.effort_limit = e;
        }
    }
    if let Some(values) = per_joint(
        "plant_model.velocity_limit",
        &overrides.velocity_limit,
        true,
    )? {
        for (joint, v) in model.joints.iter_mut().zip(values) {
            joint.velocity_limit = v;
        }
    }
    Ok(())
}

/// Builds the run of `scenario` on `model` (already loaded from the scenario's robot file).
pub fn build<const N: usize>(
    scenario: &Scenario,
    mut model: RobotModel<N>,
) -> Result<SimSetup<N>, FieldError> {
    apply_plant_model(&scenario.plant_model, &mut model)?;
    let q0 = match &scenario.initial.q {
        Some(q) => vector::<N>("initial.q", q)?,
        None => JointVector::<N>::zeros(),
    };
    let qd0 = match &scenario.initial.qd {
        Some(qd) => vector::<N>("initial.qd", qd)?,
        None => JointVector::<N>::zeros(),
    };
    let (controller, continuous) = build_controller(&scenario.controller, &model)?;
    let ideal_plant = scenario.compare_with_ideal.then(|| {
        let ideal = PlantOptions {
            integrator: scenario.plant.integrator,
            substeps: scenario.plant.substeps,
            ..PlantOptions::ideal()
        };
        Plant::new(model.clone(), ideal, scenario.period_s, q0, qd0)
    });
    Ok(SimSetup {
        name: scenario.name.clone(),
        plant: Plant::new(model, scenario.plant, scenario.period_s, q0, qd0),
        ideal_plant,
        controller,
        settings: LoopSettings {
            duration_s: scenario.duration_s,
            period_s: scenario.period_s,
            continuous,
        },
    })
}

/// Builds the run of a loaded scenario for `N` joints (`origin` names it in errors).
pub fn build_for<const N: usize>(
    scenario: &Scenario,
    robot: config::RobotDescription,
    origin: &std::path::Path,
) -> Result<SimSetup<N>, ConfigError> {
    let model = robot.into_model::<N>().map_err(|e| e.in_file(origin))?;
    build(scenario, model).map_err(|e| e.in_file(origin))
}

/// Loads the scenario file and its robot, and builds the run for `N` joints.
pub fn load<const N: usize>(scenario_path: &std::path::Path) -> Result<SimSetup<N>, ConfigError> {
    let scenario = Scenario::load(scenario_path)?;
    build_for(&scenario, scenario.load_robot()?, scenario_path)
}
