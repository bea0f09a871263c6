use armhil::dynamics::{self, JointVector, Workspace};
use armhil::plant::implicit_friction_update;
fn main() {
    let model = armhil::config::load_model::<6>(&armhil::config::irb120_config_path()).unwrap();
    let mut ws = Workspace::new(&model);
    let mut rng = armhil::rng::Rng::new(3);
    let mut bad = 0;
    let mut hist = [0usize; 60];
    for n in 0..200000 {
        let q = JointVector::<6>::from_fn(|_, _| rng.uniform(-3.0, 3.0));
        let scale = [0.001, 0.01, 0.1, 1.0, 10.0][n % 5];
        let w = JointVector::<6>::from_fn(|_, _| rng.uniform(-scale, scale));
        let m = dynamics::crba(&model, &mut ws, &q);
        let k = [5e-4, 2.5e-4, 1e-3][n % 3];
        let u = implicit_friction_update(&model, &m, &w, k);
        hist[u.iterations] += 1;
        if !u.converged {
            bad += 1;
            if bad < 3 {
                println!("w0={w:?} k={k} it={} -> {:?}", u.iterations, u.velocity);
            }
        }
    }
    println!("unconverged {bad}");
    println!("{:?}", hist);
}
