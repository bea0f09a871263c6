#include <fstream>
#include <pinocchio/multibody.hpp>

// Rebuilds a Pinocchio model from the text dump of the URDF-built one (same joints,
// placements and inertias): parent, R (9), p (3), axis (3), mass, lever (3), inertia (9).
inline pinocchio::Model load_dump(const char *path) {
  pinocchio::Model model;
  std::ifstream in(path);
  double parent_value;
  while (in >> parent_value) {
    const auto parent = static_cast<pinocchio::JointIndex>(parent_value);
    double v[28];
    for (double &x : v) in >> x;
    Eigen::Matrix3d R;
    R << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8];
    pinocchio::SE3 placement(R, Eigen::Vector3d(v[9], v[10], v[11]));
    Eigen::Vector3d axis(v[12], v[13], v[14]);
    // URDF z axes become Pinocchio's specialised RZ joint, as buildModelFromUrdf makes them.
    auto id = axis == Eigen::Vector3d::UnitZ()
                  ? model.addJoint(parent, pinocchio::JointModelRZ(), placement, "j")
                  : model.addJoint(parent, pinocchio::JointModelRevoluteUnaligned(axis), placement, "j");
    Eigen::Matrix3d I;
    I << v[19], v[20], v[21], v[22], v[23], v[24], v[25], v[26], v[27];
    model.appendBodyToJoint(id, pinocchio::Inertia(v[15], Eigen::Vector3d(v[16], v[17], v[18]), I));
  }
  return model;
}
