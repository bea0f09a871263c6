//! Joint-space reference trajectories with velocity and acceleration.

use crate::dynamics::JointVector;

/// Desired position (rad), velocity (rad/s) and acceleration (rad/s²) at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrajectorySample<const N: usize> {
    pub q: JointVector<N>,
    pub qd: JointVector<N>,
    pub qdd: JointVector<N>,
}

/// A reference trajectory.
#[derive(Clone, Debug, PartialEq)]
pub enum Trajectory<const N: usize> {
    /// `q_i(t) = offset_i + A_i sin(2π f_i t + φ_i)`; the paper's eq. 24 is
    /// `A = [2, 1.5, 1, 2.5, 2, 3]` rad, `f = 1` Hz, no phase or offset.
    Sinusoid {
        amplitude: JointVector<N>,
        frequency_hz: JointVector<N>,
        phase_rad: JointVector<N>,
        offset: JointVector<N>,
    },
    /// Rest-to-rest quintic (minimum-jerk) segments between waypoints: between `t_k` and
    /// `t_{k+1}`, `q = q_k + (q_{k+1} - q_k) s(τ)`, `s = 10τ³ - 15τ⁴ + 6τ⁵`,
    /// `τ = (t - t_k)/(t_{k+1} - t_k)`; zero velocity and acceleration at every waypoint,
    /// held at the last one.
    Waypoints {
        times_s: Vec<f64>,
        positions: Vec<JointVector<N>>,
    },
}

impl<const N: usize> Trajectory<N> {
    /// The paper's eq. 24.
    pub fn paper_eq24() -> Self {
        debug_assert!(N == 6, "eq. 24 is defined for six joints");
        let amplitude = [2.0, 1.5, 1.0, 2.5, 2.0, 3.0];
        Trajectory::Sinusoid {
            amplitude: JointVector::<N>::from_fn(|i, _| amplitude[i % 6]),
            frequency_hz: JointVector::<N>::repeat(1.0),
            phase_rad: JointVector::<N>::zeros(),
            offset: JointVector::<N>::zeros(),
        }
    }

    /// Samples the trajectory at `t` seconds.
    pub fn sample(&self, t: f64) -> TrajectorySample<N> {
        match self {
            Trajectory::Sinusoid {
                amplitude,
                frequency_hz,
                phase_rad,
                offset,
            } => {
                let mut s = TrajectorySample {
                    q: *offset,
                    qd: JointVector::<N>::zeros(),
                    qdd: JointVector::<N>::zeros(),
                };
                for i in 0..N {
                    let w = std::f64::consts::TAU * frequency_hz[i];
                    let (sin, cos) = (w * t + phase_rad[i]).sin_cos();
                    s.q[i] += amplitude[i] * sin;
                    s.qd[i] = amplitude[i] * w * cos;
                    s.qdd[i] = -amplitude[i] * w * w * sin;
                }
                s
            }
            Trajectory::Waypoints { times_s, positions } => waypoint_sample(times_s, positions, t),
        }
    }
}

fn waypoint_sample<const N: usize>(
    times: &[f64],
    positions: &[JointVector<N>],
    t: f64,
) -> TrajectorySample<N> {
    let rest = |q: JointVector<N>| TrajectorySample {
        q,
        qd: JointVector::<N>::zeros(),
        qdd: JointVector::<N>::zeros(),
    };
    if t <= times[0] {
        return rest(positions[0]);
    }
    let Some(k) = times.windows(2).position(|w| t < w[1]) else {
        return rest(positions[positions.len() - 1]);
    };
    let duration = times[k + 1] - times[k];
    let tau = (t - times[k]) / duration;
    let s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
    let ds = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / duration;
    let dds = 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * tau * tau) / (duration * duration);
    let delta = positions[k + 1] - positions[k];
    TrajectorySample {
        q: positions[k] + delta * s,
        qd: delta * ds,
        qdd: delta * dds,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_derivatives<const N: usize>(traj: &Trajectory<N>, t_end: f64) {
        let h = 1e-6;
        let mut t = 0.013;
        while t < t_end {
            let s = traj.sample(t);
            let (p, m) = (traj.sample(t + h), traj.sample(t - h));
            assert!(((p.q - m.q) / (2.0 * h) - s.qd).amax() < 1e-6 * (1.0 + s.qd.amax()));
            assert!(((p.qd - m.qd) / (2.0 * h) - s.qdd).amax() < 1e-5 * (1.0 + s.qdd.amax()));
            t += 0.0371;
        }
    }

    #[test]
    fn paper_trajectory_matches_eq24() {
        let traj = Trajectory::<6>::paper_eq24();
        let s = traj.sample(0.125);
        let k = (std::f64::consts::TAU * 0.125).sin();
        assert!((s.q[1] - 1.5 * k).abs() < 1e-15);
        assert!(
            (s.qd[5] - 3.0 * std::f64::consts::TAU * (std::f64::consts::TAU * 0.125).cos()).abs()
                < 1e-12
        );
        check_derivatives(&traj, 2.0);
    }

    #[test]
    fn waypoints_are_smooth_and_rest_at_the_ends() {
        let traj = Trajectory::<2>::Waypoints {
            times_s: vec![0.0, 1.0, 2.5],
            positions: vec![
                JointVector::<2>::new(0.0, 1.0),
                JointVector::<2>::new(1.0, -1.0),
                JointVector::<2>::new(0.5, 0.0),
            ],
        };
        check_derivatives(&traj, 2.4);
        for t in [0.0, 1.0, 2.5, 3.0] {
            let s = traj.sample(t);
            assert!(
                s.qd.amax() < 1e-12 && s.qdd.amax() < 1e-9,
                "not at rest at {t}"
            );
        }
        assert_eq!(traj.sample(3.0).q, JointVector::<2>::new(0.5, 0.0));
        assert!((traj.sample(0.5).q[0] - 0.5).abs() < 1e-12);
    }
}
