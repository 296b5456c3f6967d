// HandModel queries and double-precision forward kinematics. The config reader lives in
// hand_config.cpp, subject shapes in hand_shape.cpp.
#include "fingertrack/hand/hand_model.h"

#include <algorithm>
#include <cmath>

#include "fingertrack/core/error.h"
#include "fingertrack/hand/kinematics.h"
#include "hand_builder.h"

namespace fingertrack::hand {

HandModel HandModelBuilder::build() {
  HandModel m;
  FT_ASSERT(!bones.empty() && bones[0].parent == -1, "the first bone must be the root");
  int next_dof = 0;
  for (int b = 0; b < int(bones.size()); ++b) {
    const BoneSpec& bone = bones[b];
    FT_ASSERT(b == 0 || (bone.parent >= 0 && bone.parent < b), "bone ", bone.name,
              " must have an earlier parent");
    FT_ASSERT(bone.first_dof == next_dof, "bone ", bone.name, " dofs out of order");
    for (int d = 0; d < bone.num_dofs; ++d) {
      const DofSpec& dof = dofs[bone.first_dof + d];
      FT_ASSERT(dof.bone == b && dof.axis >= 0 && dof.axis < 3 && dof.lower <= dof.upper,
                "bad dof ", dof.name);
    }
    next_dof += bone.num_dofs;
  }
  FT_ASSERT(next_dof == int(dofs.size()), "dof count mismatch");
  for (const MarkerSpec& mk : markers)
    FT_ASSERT(mk.bone >= 0 && mk.bone < int(bones.size()), "marker ", mk.name, " has no bone");
  for (const SensorSpec& s : sensors)
    FT_ASSERT(s.bone >= 0 && s.bone < int(bones.size()), "sensor ", s.name, " has no bone");
  m.name_ = std::move(name);
  m.hand_side_ = std::move(hand_side);
  m.config_text_ = std::move(config_text);
  m.bones_ = std::move(bones);
  m.dofs_ = std::move(dofs);
  m.markers_ = std::move(markers);
  m.sensors_ = std::move(sensors);
  m.length_axis_H_ = length_axis_H.normalized();
  m.width_axis_H_ = width_axis_H.normalized();
  return m;
}

std::vector<std::string> HandModel::joint_names() const {
  std::vector<std::string> out;
  out.reserve(dofs_.size());
  for (const DofSpec& d : dofs_) out.push_back(d.name);
  return out;
}

std::vector<std::string> HandModel::marker_names() const {
  std::vector<std::string> out;
  out.reserve(markers_.size());
  for (const MarkerSpec& m : markers_) out.push_back(m.name);
  return out;
}

std::vector<std::string> HandModel::sensor_names() const {
  std::vector<std::string> out;
  out.reserve(sensors_.size());
  for (const SensorSpec& s : sensors_) out.push_back(s.name);
  return out;
}

std::vector<int> HandModel::alignment_markers() const {
  std::vector<int> out;
  for (int i = 0; i < num_markers(); ++i)
    if (markers_[i].alignment) out.push_back(i);
  return out;
}

std::vector<int> HandModel::sensor_bones() const {
  std::vector<int> out;
  out.reserve(sensors_.size());
  for (const SensorSpec& s : sensors_) out.push_back(s.bone);
  return out;
}

namespace {
template <typename Spec>
int find_by_name(const std::vector<Spec>& specs, const std::string& name) {
  for (int i = 0; i < int(specs.size()); ++i)
    if (specs[i].name == name) return i;
  return -1;
}
}  // namespace

int HandModel::bone_index(const std::string& name) const { return find_by_name(bones_, name); }
int HandModel::marker_index(const std::string& name) const {
  return find_by_name(markers_, name);
}
int HandModel::dof_index(const std::string& name) const { return find_by_name(dofs_, name); }
int HandModel::root_sensor() const {
  for (int s = 0; s < num_sensors(); ++s)
    if (bones_[size_t(sensors_[size_t(s)].bone)].parent < 0) return s;
  return -1;
}
int HandModel::sensor_index(const std::string& name) const {
  return find_by_name(sensors_, name);
}

Eigen::VectorXd HandModel::lower_limits() const {
  Eigen::VectorXd v(num_dofs());
  for (int i = 0; i < num_dofs(); ++i) v[i] = dofs_[i].lower;
  return v;
}

Eigen::VectorXd HandModel::upper_limits() const {
  Eigen::VectorXd v(num_dofs());
  for (int i = 0; i < num_dofs(); ++i) v[i] = dofs_[i].upper;
  return v;
}

void HandModel::clamp_to_limits(double* angles) const {
  for (int i = 0; i < num_dofs(); ++i)
    angles[i] = std::clamp(angles[i], dofs_[i].lower, dofs_[i].upper);
}

Eigen::Matrix3Xd HandModel::rest_markers_H() const {
  HandData data = make_data();
  const std::vector<double> zeros(dofs_.size(), 0.0);
  forward_kinematics(Eigen::Isometry3d::Identity(), zeros.data(), &data);
  return data.p_WM;
}

HandData HandModel::make_data() const {
  HandData d;
  d.X_WB.assign(bones_.size(), Eigen::Isometry3d::Identity());
  d.p_WM = Eigen::Matrix3Xd::Zero(3, num_markers());
  d.R_WS.assign(sensors_.size(), Eigen::Quaterniond::Identity());
  return d;
}

void HandModel::forward_kinematics(const Eigen::Isometry3d& X_WH, const double* angles,
                                   HandData* data) const {
  FT_ASSERT(data != nullptr, "forward_kinematics: no HandData");
  FT_ASSERT(data->X_WB.size() == bones_.size() && data->p_WM.cols() == num_markers() &&
                data->R_WS.size() == sensors_.size(),
            "forward_kinematics: HandData was not made by this model's make_data()");
  FT_ASSERT(angles != nullptr || dofs_.empty(), "forward_kinematics: no angles");
  forward_kinematics_with(*this, X_WH, angles, nullptr, nullptr,
                          [](double q, double* sn, double* cs) {
                            *cs = std::cos(q);
                            *sn = std::sin(q);
                          },
                          data);
}

}  // namespace fingertrack::hand
