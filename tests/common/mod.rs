//! Helpers shared by the integration tests.
#![allow(dead_code)]

pub mod domain;
pub mod hil_process;
pub mod python;
pub mod standalone;
pub mod trajectory_csv;

#[allow(unused_imports)] // some test crates read CSVs, others only compare them
pub use trajectory_csv::read_trajectory_csv;

use std::path::PathBuf;

use armhil::config;
use armhil::dynamics::JointVector;
use armhil::model::RobotModel;
use armhil::rng::Rng;

/// A test's own iceoryx2 domain, removed ([`domain::remove_domain`]) when the guard is
/// dropped, also when the test panics. Bind it before the test's endpoints, so that it drops
/// after them (locals drop in reverse order).
pub struct OwnedDomain(pub String);

impl Drop for OwnedDomain {
    fn drop(&mut self) {
        domain::remove_domain(&self.0);
    }
}

/// `tests/data/`: the Pinocchio reference data, vendored (see its README.md).
pub fn reference_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

/// The paper's IRB 120 from configs/irb120.toml.
pub fn irb120() -> RobotModel<6> {
    config::load_model::<6>(&config::irb120_config_path()).expect("configs/irb120.toml loads")
}

/// `configs/robots/`: the URDFs shipped with armhil (UR5, Panda, xArm 7).
pub fn robots_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("configs/robots")
}

/// The same robot from the reference URDF, read as the paper's: gravity 9.807 m/s² and the
/// D-H flange link as the tip.
pub fn irb120_urdf() -> RobotModel<6> {
    let options = config::LoadOptions {
        gravity: Some([0.0, 0.0, -9.807]),
        tip: Some("dh_frame_6".into()),
        ..Default::default()
    };
    config::load_description_with(&reference_dir().join("irb120_paper.urdf"), &options)
        .expect("reference URDF loads")
        .into_model::<6>()
        .expect("six joints")
}

/// Uniform random joint vector in [-scale, scale).
pub fn random_vector<const N: usize>(rng: &mut Rng, scale: f64) -> JointVector<N> {
    JointVector::<N>::from_fn(|_, _| rng.uniform(-scale, scale))
}

/// Largest absolute element difference.
pub fn max_abs_diff<R: nalgebra::Dim, C: nalgebra::Dim, S1, S2>(
    a: &nalgebra::Matrix<f64, R, C, S1>,
    b: &nalgebra::Matrix<f64, R, C, S2>,
) -> f64
where
    S1: nalgebra::RawStorage<f64, R, C>,
    S2: nalgebra::RawStorage<f64, R, C>,
{
    a.iter()
        .zip(b.iter())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// A 7-joint arm with general (non-z) axes, offsets and full inertias, in URDF form: proves
/// the algorithms do not rely on the D-H structure of the IRB 120.
pub const GENERAL_ARM_URDF: &str = r#"<?xml version="1.0"?>
<robot name="general7">
  <link name="base"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0.1 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="100" velocity="3"/><dynamics damping="0.5" friction="1.0"/></joint>
  <link name="l1"><inertial><origin xyz="0.01 0.02 0.1" rpy="0.2 0.1 0"/><mass value="3"/>
    <inertia ixx="0.02" ixy="0.001" ixz="0.0" iyy="0.025" iyz="0.002" izz="0.015"/></inertial></link>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.05 0 0.2" rpy="0 0.3 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="100" velocity="3"/></joint>
  <link name="l2"><inertial><origin xyz="0.1 0 0.05" rpy="0 0 0.4"/><mass value="2.5"/>
    <inertia ixx="0.01" ixy="0" ixz="0.001" iyy="0.03" iyz="0" izz="0.028"/></inertial></link>
  <joint name="j3" type="continuous"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.3 0.02 0" rpy="0 0 0.2"/><axis xyz="1 0 0"/>
    <limit effort="50" velocity="3"/></joint>
  <link name="l3"><inertial><origin xyz="0.1 0.01 0" rpy="0 0 0"/><mass value="1.5"/>
    <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="j4" type="revolute"><parent link="l3"/><child link="l4"/>
    <origin xyz="0.25 0 0" rpy="0.5 0 0"/><axis xyz="0 0.6 0.8"/>
    <limit lower="-2" upper="2" effort="30" velocity="3"/></joint>
  <link name="l4"><inertial><origin xyz="0.05 0 0" rpy="0 0 0"/><mass value="1.0"/>
    <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.003"/></inertial></link>
  <joint name="j4_fixed" type="fixed"><parent link="l4"/><child link="l4_sensor"/>
    <origin xyz="0.02 0 0.01" rpy="0 0 0"/></joint>
  <link name="l4_sensor"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.2"/>
    <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/></inertial></link>
  <joint name="j5" type="revolute"><parent link="l4_sensor"/><child link="l5"/>
    <origin xyz="0.1 0 0" rpy="0 -0.4 0"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="30" velocity="3"/></joint>
  <link name="l5"><inertial><origin xyz="0 0.03 0" rpy="0 0 0"/><mass value="0.8"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0012" iyz="0" izz="0.0011"/></inertial></link>
  <joint name="j6" type="revolute"><parent link="l5"/><child link="l6"/>
    <origin xyz="0 0.08 0" rpy="-1.57 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="10" velocity="3"/></joint>
  <link name="l6"><inertial><origin xyz="0 0 0.02" rpy="0 0 0"/><mass value="0.4"/>
    <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0003"/></inertial></link>
  <joint name="j7" type="revolute"><parent link="l6"/><child link="l7"/>
    <origin xyz="0 0 0.06" rpy="0 0 0"/><axis xyz="1 1 0"/>
    <limit lower="-3" upper="3" effort="5" velocity="3"/></joint>
  <link name="l7"><inertial><origin xyz="0 0 0.01" rpy="0 0 0"/><mass value="0.1"/>
    <inertia ixx="0.00005" ixy="0" ixz="0" iyy="0.00005" iyz="0" izz="0.00008"/></inertial></link>
  <joint name="tool" type="fixed"><parent link="l7"/><child link="tool0"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/></joint>
  <link name="tool0"/>
</robot>
"#;

/// The general 7-joint arm, loaded through the URDF importer.
pub fn general_arm() -> RobotModel<7> {
    config::parse_description(GENERAL_ARM_URDF, std::path::Path::new("general7.urdf"))
        .expect("general arm loads")
        .into_model::<7>()
        .expect("seven joints")
}
