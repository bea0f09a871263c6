//! `armhil eval`: every dynamics quantity for a list of states, in the reference file's layout.

use serde::Serialize;
use serde_json::Value;

use crate::dynamics::{self, JointVector, Workspace};
use crate::model::RobotModel;

/// One input state: `q`, `qd` (required), `qdd`, `tau` (zero when absent).
#[derive(Clone, Debug, PartialEq)]
pub struct EvalState {
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
    pub tau: Vec<f64>,
}

/// Why the states file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum StatesParseError {
    #[error("not valid JSON: {0}")]
    Json(#[from] serde_json::Error),
    #[error("expected a JSON array of states or an object with a \"samples\" array")]
    Shape,
    #[error("{field}: {reason}")]
    Field { field: String, reason: String },
}

/// Reads states from a JSON array, or from an object holding a `samples` array (the
/// reference file). Every vector must have `dof` finite numbers.
pub fn parse_states(text: &str, dof: usize) -> Result<Vec<EvalState>, StatesParseError> {
    let value: Value = serde_json::from_str(text)?;
    let (prefix, samples) = match &value {
        Value::Array(a) => ("", a),
        Value::Object(o) => match o.get("samples") {
            Some(Value::Array(a)) => ("samples", a),
            _ => return Err(StatesParseError::Shape),
        },
        _ => return Err(StatesParseError::Shape),
    };
    samples
        .iter()
        .enumerate()
        .map(|(i, sample)| {
            let vector = |key: &str, required: bool| -> Result<Vec<f64>, StatesParseError> {
                let field = format!("{prefix}[{i}].{key}");
                let bad = |reason: String| StatesParseError::Field {
                    field: field.clone(),
                    reason,
                };
                match sample.get(key) {
                    None if !required => Ok(vec![0.0; dof]),
                    None => Err(bad("missing".into())),
                    Some(Value::Array(items)) if items.len() == dof => items
                        .iter()
                        .map(|x| match x.as_f64() {
                            Some(v) if v.is_finite() => Ok(v),
                            _ => Err(bad(format!("{x} is not a finite number"))),
                        })
                        .collect(),
                    Some(other) => Err(bad(format!(
                        "expected an array of {dof} numbers, got {other}"
                    ))),
                }
            };
            Ok(EvalState {
                q: vector("q", true)?,
                qd: vector("qd", true)?,
                qdd: vector("qdd", false)?,
                tau: vector("tau", false)?,
            })
        })
        .collect()
}

/// Under which name the tip pose is reported.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PoseField {
    /// `T06`: D-H frame N of a D-H table (the IRB 120 reference's name).
    T06,
    /// `T_tip`: the URDF tip link (the arms' reference files' name).
    Tip,
}

/// The quantities reported for one state (field names of the reference file).
#[derive(Clone, Debug, Serialize)]
#[allow(non_snake_case)]
pub struct EvalResult {
    /// The tip pose (4x4) for a D-H table.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub T06: Option<Vec<Vec<f64>>>,
    /// The tip pose (4x4) for a URDF.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub T_tip: Option<Vec<Vec<f64>>>,
    pub M: Vec<Vec<f64>>,
    pub g: Vec<f64>,
    pub c_qd: Vec<f64>,
    pub nle: Vec<f64>,
    pub C: Vec<Vec<f64>>,
    pub rnea_tau: Vec<f64>,
    pub aba_qdd: Vec<f64>,
    pub kinetic_energy: f64,
    pub potential_energy: f64,
}

fn rows<R: nalgebra::Dim, C: nalgebra::Dim, S: nalgebra::RawStorage<f64, R, C>>(
    m: &nalgebra::Matrix<f64, R, C, S>,
) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|r| (0..m.ncols()).map(|c| m[(r, c)]).collect())
        .collect()
}

/// Evaluates every quantity for one state.
pub fn evaluate<const N: usize>(
    model: &RobotModel<N>,
    ws: &mut Workspace<N>,
    s: &EvalState,
    pose_field: PoseField,
) -> EvalResult {
    let q = JointVector::<N>::from_column_slice(&s.q);
    let qd = JointVector::<N>::from_column_slice(&s.qd);
    let qdd = JointVector::<N>::from_column_slice(&s.qdd);
    let tau = JointVector::<N>::from_column_slice(&s.tau);
    dynamics::forward_kinematics(model, ws, &q);
    let tip = rows(&dynamics::flange_pose(model, ws));
    let g = dynamics::gravity(model, ws, &q);
    let nle = dynamics::nonlinear_effects(model, ws, &q, &qd);
    EvalResult {
        T06: (pose_field == PoseField::T06).then(|| tip.clone()),
        T_tip: (pose_field == PoseField::Tip).then_some(tip),
        M: rows(dynamics::crba(model, ws, &q)),
        g: g.as_slice().to_vec(),
        c_qd: (nle - g).as_slice().to_vec(),
        nle: nle.as_slice().to_vec(),
        C: rows(&dynamics::coriolis_matrix(model, ws, &q, &qd)),
        rnea_tau: dynamics::rnea(model, ws, &q, &qd, &qdd).as_slice().to_vec(),
        aba_qdd: dynamics::aba(model, ws, &q, &qd, &tau).as_slice().to_vec(),
        kinetic_energy: dynamics::kinetic_energy(model, ws, &q, &qd),
        potential_energy: dynamics::potential_energy(model, ws, &q),
    }
}

/// Evaluates every state.
pub fn evaluate_all<const N: usize>(
    model: &RobotModel<N>,
    states: &[EvalState],
    pose_field: PoseField,
) -> Vec<EvalResult> {
    let mut ws = Workspace::new(model);
    states
        .iter()
        .map(|s| evaluate(model, &mut ws, s, pose_field))
        .collect()
}
