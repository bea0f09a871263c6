//! The quasi-physical plant: rigid bodies (ABA) plus joint friction, armature, drive limits,
//! end stops and a sensor model, stepped at a fixed control period.
//!
//! One [`Plant::step`] covers `[t_k, t_k + period)` in a short pipeline:
//! 1. actuate: sanitise the command (NaN/inf/out of range are counted, never applied);
//! 2. per substep `h`: accelerate (rigid `q̈` with the drive's limits and end stops: by ABA,
//!    or, with friction on, as `M⁻¹ (τ - h(q, q̇))` at the substep's start, see
//!    [`Plant::prepare`]),
//!    friction (backward Euler for the velocity, `M (q̇⁺ - q̇ - h q̈) + h τ_F(q̇⁺) = 0`, which
//!    gives the friction torque `τ_F* = τ_F(q̇⁺)` that sticking or sliding needs over the
//!    substep), integrate (RK4 with `τ_F*` held, or semi-implicit Euler `q⁺ = q + h q̇⁺`).
//!    Friction is thus implicit (stable whatever its stiffness near zero velocity: the
//!    flange's 4e-6 kg m² meets slopes of 2e3 N m s/rad) and first-order accurate, the rest
//!    keeps RK4's order; a sticking joint does not creep, because the position update already
//!    sees the friction that holds it;
//! 3. guard: a non-finite result restores the previous state at rest and is counted;
//! 4. sense: quantization and noise produce the reported state.

mod actuation;
mod faults;
mod friction_step;
mod options;
mod sensor;

pub use faults::{BadValue, FaultCounters};
pub use friction_step::{implicit_friction_update, FrictionUpdate};
pub use options::{
    EndStops, Integrator, NonFiniteTorque, OutOfRangeTorque, PlantOptions, SensorOptions,
};

use actuation::LimitsHit;
use sensor::Sensor;

use nalgebra::{Cholesky, Const};

use crate::dynamics::{self, JointVector, Workspace};
use crate::model::RobotModel;

/// The true state of the plant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantState<const N: usize> {
    /// Simulated time, s.
    pub t: f64,
    /// Joint positions, rad.
    pub q: JointVector<N>,
    /// Joint velocities, rad/s.
    pub qd: JointVector<N>,
}

/// A torque source evaluated inside the integrator (continuous-time feedthrough); a plain
/// command held over the period is [`HeldTorque`].
pub trait TorqueInput<const N: usize> {
    /// Motor torque command at time `t` (s) in the state `(q, q̇)`, N m.
    fn torque(&mut self, t: f64, q: &JointVector<N>, qd: &JointVector<N>) -> JointVector<N>;
}

/// A command held constant over the period (zero-order hold).
pub struct HeldTorque<const N: usize>(pub JointVector<N>);

impl<const N: usize> TorqueInput<N> for HeldTorque<N> {
    #[inline]
    fn torque(&mut self, _t: f64, _q: &JointVector<N>, _qd: &JointVector<N>) -> JointVector<N> {
        self.0
    }
}

/// The plant. Construction allocates; stepping does not.
pub struct Plant<const N: usize> {
    model: RobotModel<N>,
    ws: Workspace<N>,
    options: PlantOptions,
    period_s: f64,
    state: PlantState<N>,
    initial: PlantState<N>,
    measured: (JointVector<N>, JointVector<N>),
    sensor: Sensor<N>,
    last_valid_command: JointVector<N>,
    applied: JointVector<N>,
    stop_stiffness: JointVector<N>,
    stop_damping: JointVector<N>,
    friction_work: JointVector<N>,
    faults: FaultCounters,
    /// The torque-free part of the next substep's first stage, once computed for its state.
    /// The workspace's `M(q)` is that state's too (only `crba` writes it, and only here), so
    /// the friction update that follows the first stage uses it as it is.
    torque_free: Option<TorqueFree<N>>,
}

/// What a substep's first stage needs of its start `(q, q̇)` before the torque is known, with
/// friction on (the friction update factorises `M(q)` there anyway): `q̈ = M⁻¹ (τ - h)`.
#[derive(Clone, Copy, Debug)]
struct TorqueFree<const N: usize> {
    q: JointVector<N>,
    qd: JointVector<N>,
    /// `h(q, q̇) = C(q, q̇) q̇ + g(q)`, N m.
    bias: JointVector<N>,
    /// `M(q)` with armature, factorised; None if it is not positive definite (a non-finite
    /// state).
    mass: Option<Cholesky<f64, Const<N>>>,
}

impl<const N: usize> Plant<N> {
    /// A plant of `model` at `(q0, q̇0)`, stepped every `period_s` seconds.
    pub fn new(
        model: RobotModel<N>,
        options: PlantOptions,
        period_s: f64,
        q0: JointVector<N>,
        qd0: JointVector<N>,
    ) -> Self {
        let mut ws = Workspace::new(&model);
        let m0 = *dynamics::crba(&model, &mut ws, &JointVector::<N>::zeros());
        let stops = options.end_stops.unwrap_or_default();
        let stop_stiffness =
            JointVector::<N>::from_fn(|i, _| m0[(i, i)] * stops.natural_frequency.powi(2));
        let stop_damping = JointVector::<N>::from_fn(|i, _| {
            m0[(i, i)] * 2.0 * stops.damping_ratio * stops.natural_frequency
        });
        let state = PlantState {
            t: 0.0,
            q: q0,
            qd: qd0,
        };
        let mut plant = Plant {
            model,
            ws,
            options,
            period_s,
            state,
            initial: state,
            measured: (q0, qd0),
            sensor: Sensor::new(options.sensor),
            last_valid_command: JointVector::<N>::zeros(),
            applied: JointVector::<N>::zeros(),
            stop_stiffness,
            stop_damping,
            friction_work: JointVector::<N>::zeros(),
            faults: FaultCounters::default(),
            torque_free: None,
        };
        plant.sense();
        plant
    }

    /// Back to the initial state with counters cleared (the sensor's noise stream restarts).
    pub fn reset(&mut self) {
        self.state = self.initial;
        self.sensor = Sensor::new(self.options.sensor);
        self.last_valid_command = JointVector::<N>::zeros();
        self.applied = JointVector::<N>::zeros();
        self.friction_work = JointVector::<N>::zeros();
        self.faults = FaultCounters::default();
        self.sense();
    }

    pub fn model(&self) -> &RobotModel<N> {
        &self.model
    }

    pub fn options(&self) -> &PlantOptions {
        &self.options
    }

    /// The true state.
    pub fn state(&self) -> &PlantState<N> {
        &self.state
    }

    /// The reported `(q, q̇)` after the sensor model, for the current state.
    pub fn measured(&self) -> &(JointVector<N>, JointVector<N>) {
        &self.measured
    }

    /// The command applied over the last period after sanitising (before drive limits), N m.
    pub fn applied_command(&self) -> &JointVector<N> {
        &self.applied
    }

    /// Cumulative friction work per joint, J (never negative).
    pub fn friction_work(&self) -> &JointVector<N> {
        &self.friction_work
    }

    pub fn faults(&self) -> &FaultCounters {
        &self.faults
    }

    /// Control period, s.
    pub fn period_s(&self) -> f64 {
        self.period_s
    }

    /// Computes what the next period's first stage needs before its torque is known (with
    /// friction on: `M(q)`, its factorisation and `h(q, q̇)` at the current state; nothing
    /// otherwise). A HIL plant calls it while it waits for the controller, so that the step
    /// after the torque arrives is shorter; a step without it computes the same thing itself,
    /// so results are bit-identical either way.
    pub fn prepare(&mut self) {
        if self.options.friction {
            let (q, qd) = (self.state.q, self.state.qd);
            self.torque_free_at(&q, &qd);
        }
    }

    /// One period with the brakes on (the safe state after a fault): the arm holds its
    /// position at zero velocity while time advances.
    pub fn step_braked(&mut self) {
        self.state.qd = JointVector::<N>::zeros();
        self.state.t += self.period_s;
        self.applied = JointVector::<N>::zeros();
        self.sense();
    }

    /// The actuate stage on its own: sanitises `command` per the options (every bad value is
    /// counted in [`Plant::faults`]) and holds the result for the next period; returns it, N m
    /// (what a recording shows as applied).
    pub fn actuate(&mut self, command: &JointVector<N>) -> JointVector<N> {
        self.applied = actuation::sanitize_command(
            &self.options,
            command,
            &mut self.last_valid_command,
            &mut self.faults,
            self.state.t,
        );
        self.applied
    }

    /// Advances one period with the command of the last [`Plant::actuate`] held.
    pub fn step_actuated(&mut self) {
        self.advance(&mut HeldTorque(self.applied), self.applied);
    }

    /// Advances one period applying `command` (zero-order hold): actuate, then step.
    pub fn step(&mut self, command: &JointVector<N>) {
        self.actuate(command);
        self.step_actuated();
    }

    /// Advances one period with a torque evaluated inside the integrator (trusted sources
    /// only: no sanitising; the drive's limits still apply). The input is evaluated once at
    /// the start of the period: that value is both the applied command and the first stage's
    /// torque.
    pub fn step_with<I: TorqueInput<N>>(&mut self, input: &mut I) {
        self.applied = input.torque(self.state.t, &self.state.q, &self.state.qd);
        self.advance(input, self.applied);
    }

    /// One period; `first` is the input's torque at the period's start, `(t, q, q̇)` now.
    fn advance<I: TorqueInput<N>>(&mut self, input: &mut I, first: JointVector<N>) {
        let before = self.state;
        let substeps = self.options.substeps.max(1);
        let h = self.period_s / substeps as f64;
        let mut hit = LimitsHit::default();
        let mut touching = false;
        for s in 0..substeps {
            let t0 = before.t + s as f64 * h;
            let (q0, v0) = (self.state.q, self.state.qd);
            let no_bias = JointVector::<N>::zeros();
            let command = if s == 0 {
                first
            } else {
                input.torque(t0, &q0, &v0)
            };
            let tau = self.applied_torque(&command, &q0, &v0, &no_bias, &mut hit, &mut touching);
            let a0 = if self.options.friction {
                let first = self.torque_free_at(&q0, &v0);
                match first.mass {
                    Some(mass) => mass.solve(&(tau - first.bias)),
                    None => JointVector::<N>::from_element(f64::NAN),
                }
            } else {
                dynamics::aba(&self.model, &mut self.ws, &q0, &v0, &tau)
            };
            let (friction, a_first) = match self.friction(&(v0 + a0 * h), h) {
                Some(update) => (update.torque, (update.velocity - v0) / h),
                None => (no_bias, a0),
            };
            match self.options.integrator {
                Integrator::Rk4 => {
                    self.rk4(input, t0, h, a_first, &friction, &mut hit, &mut touching)
                }
                Integrator::SemiImplicitEuler => {
                    self.state.qd = v0 + a_first * h;
                    self.state.q = q0 + self.state.qd * h;
                }
            }
        }
        self.state.t = before.t + self.period_s;
        if hit.saturated {
            self.faults.saturated_periods += 1;
        }
        if hit.velocity_limited {
            self.faults.velocity_limited_periods += 1;
        }
        if touching {
            self.faults.end_stop_periods += 1;
        }
        let finite = self
            .state
            .q
            .iter()
            .chain(self.state.qd.iter())
            .all(|x| x.is_finite());
        if !finite {
            self.faults.state_resets += 1;
            self.state.q = before.q;
            self.state.qd = JointVector::<N>::zeros();
        }
        self.sense();
    }

    fn sense(&mut self) {
        self.measured = self
            .sensor
            .measure(&self.state.q, &self.state.qd, self.period_s);
    }

    /// The joint torque the rigid bodies feel, N m: the drive's output for `command` (limits
    /// applied), plus the end stops' spring-damper, minus the held `friction`.
    #[inline]
    fn applied_torque(
        &self,
        command: &JointVector<N>,
        q: &JointVector<N>,
        qd: &JointVector<N>,
        friction: &JointVector<N>,
        hit: &mut LimitsHit,
        touching: &mut bool,
    ) -> JointVector<N> {
        let mut tau =
            actuation::drive_torque(&self.model, &self.options, command, qd, hit) - friction;
        if self.options.end_stops.is_some() {
            *touching |= actuation::end_stop_torque(
                &self.model,
                &self.stop_stiffness,
                &self.stop_damping,
                q,
                qd,
                &mut tau,
            );
        }
        tau
    }

    /// The torque-free part of a first stage at `(q, q̇)`, computed unless it already is.
    fn torque_free_at(&mut self, q: &JointVector<N>, qd: &JointVector<N>) -> TorqueFree<N> {
        let same_bits = |a: &JointVector<N>, b: &JointVector<N>| {
            a.iter()
                .zip(b.iter())
                .all(|(x, y)| x.to_bits() == y.to_bits())
        };
        if let Some(ready) = self.torque_free {
            // Bit for bit (not `==`, for which -0.0 is 0.0): the same inputs, the same result.
            if same_bits(&ready.q, q) && same_bits(&ready.qd, qd) {
                return ready;
            }
        }
        let bias = dynamics::nonlinear_effects(&self.model, &mut self.ws, q, qd);
        let mass = dynamics::crba(&self.model, &mut self.ws, q).cholesky();
        let ready = TorqueFree {
            q: *q,
            qd: *qd,
            bias,
            mass,
        };
        self.torque_free = Some(ready);
        ready
    }

    /// Classic RK4 over `h` on `(q, q̇)` with the friction torque held; the first stage's
    /// acceleration `a1` is already known.
    #[allow(clippy::too_many_arguments)]
    fn rk4<I: TorqueInput<N>>(
        &mut self,
        input: &mut I,
        t0: f64,
        h: f64,
        a1: JointVector<N>,
        friction: &JointVector<N>,
        hit: &mut LimitsHit,
        touching: &mut bool,
    ) {
        let q0 = self.state.q;
        let v0 = self.state.qd;
        let q2 = q0 + v0 * (h / 2.0);
        let v2 = v0 + a1 * (h / 2.0);
        let mut stage = |plant: &mut Self, t: f64, q: &JointVector<N>, v: &JointVector<N>| {
            let command = input.torque(t, q, v);
            let tau = plant.applied_torque(&command, q, v, friction, hit, touching);
            dynamics::aba(&plant.model, &mut plant.ws, q, v, &tau)
        };
        let a2 = stage(self, t0 + h / 2.0, &q2, &v2);
        let q3 = q0 + v2 * (h / 2.0);
        let v3 = v0 + a2 * (h / 2.0);
        let a3 = stage(self, t0 + h / 2.0, &q3, &v3);
        let q4 = q0 + v3 * h;
        let v4 = v0 + a3 * h;
        let a4 = stage(self, t0 + h, &q4, &v4);
        self.state.q = q0 + (v0 + v2 * 2.0 + v3 * 2.0 + v4) * (h / 6.0);
        self.state.qd = v0 + (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (h / 6.0);
    }

    /// Backward-Euler friction over `h` from the frictionless predicted velocity
    /// `predicted = q̇ + h q̈` at the current configuration; `None` with friction off.
    fn friction(&mut self, predicted: &JointVector<N>, h: f64) -> Option<FrictionUpdate<N>> {
        if !self.options.friction {
            return None;
        }
        // `M(q)` at this substep's start: the first stage's `torque_free_at` just filled it.
        let update = implicit_friction_update(&self.model, &self.ws.mass_matrix, predicted, h);
        if !update.converged {
            self.faults.friction_solver_unconverged += 1;
        }
        self.friction_work += update.work;
        Some(update)
    }
}
