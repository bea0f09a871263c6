//! What a robot file does not say and a scenario or the command line may: joints to lock,
//! gravity, the reported tip frame.

use serde::Deserialize;

use super::FieldError;

/// Gravity for URDF models (a URDF carries none), m/s²: standard gravity, 9.81 downward.
/// The IRB 120's TOML keeps the paper's 9.807.
pub const URDF_DEFAULT_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

/// A joint held fixed at `position` (rad for revolute, m for prismatic joints).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LockedJoint {
    pub name: String,
    #[serde(default)]
    pub position: f64,
}

impl std::str::FromStr for LockedJoint {
    type Err = String;

    /// `NAME` (at 0) or `NAME=POSITION`.
    fn from_str(s: &str) -> Result<Self, String> {
        let (name, position) = match s.split_once('=') {
            None => (s, 0.0),
            Some((name, p)) => (
                name,
                p.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| {
                        format!("{s:?}: the position after '=' must be a finite number")
                    })?,
            ),
        };
        if name.trim().is_empty() {
            return Err(format!("{s:?}: expected NAME or NAME=POSITION"));
        }
        Ok(LockedJoint {
            name: name.trim().to_string(),
            position,
        })
    }
}

/// How a robot file is read beyond its own contents.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LoadOptions {
    /// URDF joints made fixed (prismatic fingers, mimic joints, a joint not to be driven).
    pub lock_joints: Vec<LockedJoint>,
    /// Gravity in the root frame, m/s²; None: the TOML file's, or
    /// [`URDF_DEFAULT_GRAVITY`] for a URDF.
    pub gravity: Option<[f64; 3]>,
    /// The URDF link whose pose is reported as the tip (`T_tip`, the flange Jacobian); None:
    /// the child link of the last moving joint. A D-H table always reports D-H frame N.
    pub tip: Option<String>,
}

/// Parses `X,Y,Z` (m/s²), as `armhil eval --gravity` takes it.
pub fn parse_gravity(s: &str) -> Result<[f64; 3], String> {
    let values: Vec<f64> = s
        .split(',')
        .map(|v| v.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| format!("{s:?}: expected X,Y,Z in m/s^2: {e}"))?;
    let g: [f64; 3] = values
        .try_into()
        .map_err(|_| format!("{s:?}: expected three numbers X,Y,Z in m/s^2"))?;
    super::validate::gravity("--gravity", &g).map_err(|e: FieldError| e.reason)?;
    Ok(g)
}
