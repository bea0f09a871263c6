//! The sense stage: what the controller gets to see of the true state.

use super::options::SensorOptions;
use crate::dynamics::JointVector;
use crate::rng::Rng;

/// Encoder quantization and seeded Gaussian noise on the reported state.
#[derive(Clone, Debug)]
pub struct Sensor<const N: usize> {
    options: SensorOptions,
    rng: Rng,
    previous_position: Option<JointVector<N>>,
}

impl<const N: usize> Sensor<N> {
    pub fn new(options: SensorOptions) -> Self {
        Sensor {
            options,
            rng: Rng::new(options.seed),
            previous_position: None,
        }
    }

    /// The reported `(q, q̇)` for the true state: `q_m = round(q/Δ) Δ + n_q` with
    /// `Δ = 2π / counts_per_rev`, and with quantization `q̇_m = (q_m,k - q_m,k-1)/period`
    /// (exact `q̇` on the first sample), plus `n_q̇`.
    pub fn measure(
        &mut self,
        q: &JointVector<N>,
        qd: &JointVector<N>,
        period_s: f64,
    ) -> (JointVector<N>, JointVector<N>) {
        let mut q_m = *q;
        let mut qd_m = *qd;
        if self.options.counts_per_rev > 0 {
            let step = std::f64::consts::TAU / self.options.counts_per_rev as f64;
            q_m = q.map(|x| (x / step).round() * step);
            if let Some(previous) = self.previous_position {
                qd_m = (q_m - previous) / period_s;
            }
            self.previous_position = Some(q_m);
        }
        if self.options.position_noise_std > 0.0 {
            for x in q_m.iter_mut() {
                *x += self.options.position_noise_std * self.rng.normal();
            }
        }
        if self.options.velocity_noise_std > 0.0 {
            for x in qd_m.iter_mut() {
                *x += self.options.velocity_noise_std * self.rng.normal();
            }
        }
        (q_m, qd_m)
    }
}
