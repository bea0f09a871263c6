//! The controller's own mathematical model of the robot (may differ from the plant's).

use serde::{Deserialize, Serialize};

use crate::dynamics::{self, euler_lagrange, JointMatrix, JointVector, Workspace};
use crate::model::RobotModel;

/// Which formulation computes `M`, `C` and `g`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Formulation {
    /// Featherstone's recursive algorithms (RNEA/CRBA).
    #[default]
    Recursive,
    /// The paper's Euler-Lagrange path (eq. 14 and Christoffel symbols of its `∂M/∂q`).
    EulerLagrange,
}

/// A robot model with its workspace and formulation.
#[derive(Clone, Debug)]
pub struct MathematicalModel<const N: usize> {
    model: RobotModel<N>,
    ws: Workspace<N>,
    formulation: Formulation,
}

impl<const N: usize> MathematicalModel<N> {
    pub fn new(model: RobotModel<N>, formulation: Formulation) -> Self {
        let ws = Workspace::new(&model);
        MathematicalModel {
            model,
            ws,
            formulation,
        }
    }

    pub fn model(&self) -> &RobotModel<N> {
        &self.model
    }

    pub fn formulation(&self) -> Formulation {
        self.formulation
    }

    /// Gravity torque `g(q)`, N m.
    pub fn gravity(&mut self, q: &JointVector<N>) -> JointVector<N> {
        match self.formulation {
            Formulation::Recursive => dynamics::gravity(&self.model, &mut self.ws, q),
            Formulation::EulerLagrange => euler_lagrange::gravity(&self.model, &mut self.ws, q),
        }
    }

    /// Inverse dynamics `M(q) v + C(q, q̇) q̇ + g(q)` for a commanded acceleration `v`, N m.
    pub fn inverse_dynamics(
        &mut self,
        q: &JointVector<N>,
        qd: &JointVector<N>,
        v: &JointVector<N>,
    ) -> JointVector<N> {
        match self.formulation {
            Formulation::Recursive => dynamics::rnea(&self.model, &mut self.ws, q, qd, v),
            Formulation::EulerLagrange => {
                let m: JointMatrix<N> = euler_lagrange::mass_matrix(&self.model, &mut self.ws, q);
                let c = euler_lagrange::coriolis_matrix(&self.model, &mut self.ws, q, qd);
                m * v + c * qd + euler_lagrange::gravity(&self.model, &mut self.ws, q)
            }
        }
    }
}
