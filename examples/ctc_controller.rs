//! Bring your own controller in Rust: the paper's computed-torque law (eq. 22) written as a
//! closure over armhil's robot model, served to a running armhil-plant.
//!
//! ```text
//! cargo run --release --example ctc_controller -- [PREFIX] [DOMAIN]
//! ```
//!
//! DOMAIN defaults to `$ARMHIL_DOMAIN`, else iceoryx2's default.

use armhil::control::{FnController, Formulation, MathematicalModel, Trajectory};
use armhil::dynamics::JointVector;

fn main() -> std::process::ExitCode {
    let mut args = std::env::args().skip(1);
    let prefix = args.next().unwrap_or_else(|| "default".into());
    let domain = args
        .next()
        .unwrap_or_else(armhil::transport::domain_from_env);
    armhil::timing::install_stop_handler();

    let model = armhil::config::irb120_description()
        .into_model::<6>()
        .expect("six joints");
    let mut dynamics = MathematicalModel::new(model, Formulation::Recursive);
    let trajectory = Trajectory::<6>::paper_eq24();
    let omega_n = JointVector::<6>::from([15.0, 15.0, 15.0, 25.0, 25.0, 30.0]);
    let (kp, kd) = (omega_n.component_mul(&omega_n), omega_n * 2.0);

    // tau = M(q) (qdd_d + Kd e_dot + Kp e) + C(q, qd) qd + g(q) = rnea(q, qd, v).
    let mut controller = FnController(move |t: f64, q: &JointVector<6>, qd: &JointVector<6>| {
        let d = trajectory.sample(t);
        let v = d.qdd + kd.component_mul(&(d.qd - qd)) + kp.component_mul(&(d.q - q));
        dynamics.inverse_dynamics(q, qd, &v)
    });

    let options = armhil::hil::ControllerRunOptions {
        domain,
        prefix: prefix.clone(),
        hil: armhil::scenario::HilConfig::default().without_rt(),
        inject: None,
        run_token: 0,
        wakeup: armhil::transport::Wakeup::Futex,
    };
    match armhil::hil::run_controller(&mut controller, &options) {
        Ok(outcome) => {
            let (message, is_error) = outcome.describe(&prefix, &options.hil);
            eprintln!("ctc_controller: {message}");
            std::process::ExitCode::from(if is_error { 3 } else { 0 })
        }
        Err(e) => {
            eprintln!("ctc_controller: error: {e}");
            std::process::ExitCode::from(2)
        }
    }
}
