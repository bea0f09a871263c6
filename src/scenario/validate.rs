//! The range checks of a scenario, run at load and again after command-line overrides.

use super::{ControllerConfig, Scenario, MAX_DELAY_SAMPLES, MAX_LOCKSTEP_SPIN_US};
use crate::config::{validate, FieldError};

impl Scenario {
    /// Every range check of the scenario (run again after command-line overrides).
    pub fn validate(&self) -> Result<(), FieldError> {
        use validate::physical::{MAX_PERIODS, MAX_PERIOD_S, MIN_PERIOD_S};
        validate::file_name("name", &self.name)?;
        if let Some(g) = &self.gravity {
            validate::gravity("gravity", g)?;
        }
        for (i, lock) in self.lock_joints.iter().enumerate() {
            validate::finite(&format!("lock_joints[{i}].position"), lock.position)?;
        }
        validate::positive("duration_s", self.duration_s)?;
        validate::within("period_s", self.period_s, MIN_PERIOD_S, MAX_PERIOD_S, "s")?;
        validate::within(
            "duration_s",
            self.duration_s,
            0.0,
            MAX_PERIODS * self.period_s,
            "s (a billion periods)",
        )?;
        let p = &self.plant;
        if p.substeps == 0 || p.substeps > 10_000 {
            return Err(FieldError::new(
                "plant.substeps",
                p.substeps,
                "must be 1 to 10000",
            ));
        }
        validate::positive("plant.max_command_torque", p.max_command_torque)?;
        if let Some(stops) = &p.end_stops {
            validate::positive("plant.end_stops.natural_frequency", stops.natural_frequency)?;
            validate::non_negative("plant.end_stops.damping_ratio", stops.damping_ratio)?;
        }
        validate::non_negative(
            "plant.sensor.position_noise_std",
            p.sensor.position_noise_std,
        )?;
        validate::non_negative(
            "plant.sensor.velocity_noise_std",
            p.sensor.velocity_noise_std,
        )?;
        let delay = match &self.controller {
            ControllerConfig::ComputedTorque { delay_samples, .. }
            | ControllerConfig::PdGravity { delay_samples, .. } => *delay_samples,
            ControllerConfig::OpenLoop { frequency_hz, .. } => {
                validate::finite("controller.frequency_hz", *frequency_hz)?;
                0
            }
        };
        let h = &self.hil;
        if h.deadline_us == 0 || h.deadline_us as f64 > self.period_s * 1e6 {
            return Err(FieldError::new(
                "hil.deadline_us",
                h.deadline_us,
                "must be within the control period",
            ));
        }
        if !(0.0..=100.0).contains(&h.required_compliance_percent) {
            return Err(FieldError::new(
                "hil.required_compliance_percent",
                h.required_compliance_percent,
                "must be 0 to 100",
            ));
        }
        for (field, p) in [
            ("hil.plant_priority", h.plant_priority),
            ("hil.controller_priority", h.controller_priority),
        ] {
            if let Some(p) = p {
                if !(1..=99).contains(&p) {
                    return Err(FieldError::new(
                        field,
                        p,
                        "SCHED_FIFO priorities are 1 to 99",
                    ));
                }
            }
        }
        validate::non_negative("hil.status_interval_s", h.status_interval_s)?;
        if h.lockstep_spin_us > MAX_LOCKSTEP_SPIN_US {
            return Err(FieldError::new(
                "hil.lockstep_spin_us",
                h.lockstep_spin_us,
                format!("must be at most {MAX_LOCKSTEP_SPIN_US} µs (a spin that long only wastes a core on a slow peer)"),
            ));
        }
        if delay > MAX_DELAY_SAMPLES {
            return Err(FieldError::new(
                "controller.delay_samples",
                delay,
                format!("must be at most {MAX_DELAY_SAMPLES}"),
            ));
        }
        Ok(())
    }
}
