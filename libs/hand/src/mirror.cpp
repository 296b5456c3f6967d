// mirror_hand_model: the other hand's model (see mirror.h for the geometry).
#include "fingertrack/hand/mirror.h"

#include <cmath>

#include "fingertrack/core/error.h"
#include "fingertrack/hand/model_toml.h"

namespace fingertrack::hand {
namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() > suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

void MirrorOptions::validate() const {
  FT_CHECK_INPUT(name.find_first_of("\"\\\n") == std::string::npos, "model mirror", "name '", name,
                 "' holds a quote, backslash or line break");
}

MirroredModel mirror_hand_model(const HandModel& m, const MirrorOptions& o) {
  o.validate();
  MirroredModel out;
  const Eigen::Vector3d w = m.width_axis_H().normalized();
  const Eigen::Matrix3d S = Eigen::Matrix3d::Identity() - 2.0 * w * w.transpose();
  out.S_H = S;

  HandData rest = m.make_data();
  const std::vector<double> zero(size_t(m.num_dofs()), 0.0);
  m.forward_kinematics(Eigen::Isometry3d::Identity(), zero.data(), &rest);
  // T per bone: the root's frame is H itself, so its points map by S_H; other frames
  // reflect the axis most parallel to w (ties: the lower index, the same both ways).
  std::vector<Eigen::Matrix3d> T(size_t(m.num_bones()), S);
  out.reflected_axis.assign(size_t(m.num_bones()), -1);
  for (int b = 1; b < m.num_bones(); ++b) {
    const Eigen::Vector3d wl = rest.X_WB[size_t(b)].linear().transpose() * w;
    int k = 0;
    for (int a = 1; a < 3; ++a)
      if (std::abs(wl[a]) > std::abs(wl[k]) + 1e-12) k = a;
    out.reflected_axis[size_t(b)] = k;
    T[size_t(b)] = Eigen::Matrix3d::Identity();
    T[size_t(b)](k, k) = -1.0;
  }

  HandModelTomlOptions to;
  to.hand = m.hand_side() == "left" ? "right" : "left";
  if (!o.name.empty()) {
    to.name = o.name;
  } else if (ends_with(m.name(), "-" + m.hand_side())) {
    to.name = m.name().substr(0, m.name().size() - m.hand_side().size() - 1);
  } else {
    to.name = m.name() + "-" + to.hand;
  }
  to.description = to.hand + "-hand mirror image of " + m.name();
  to.length_axis_H = S * m.length_axis_H();
  to.width_axis_H = S * m.width_axis_H();
  out.dof_sign.assign(size_t(m.num_dofs()), 1.0);
  to.limits.resize(size_t(m.num_dofs()));
  for (int b = 0; b < m.num_bones(); ++b) {
    const BoneSpec& bs = m.bones()[size_t(b)];
    const Eigen::Matrix3d& Tb = T[size_t(b)];
    const Eigen::Matrix3d& Tp = bs.parent < 0 ? S : T[size_t(bs.parent)];
    to.offset_P.push_back(Tp * bs.offset_P);
    to.R_PB_rest.push_back(Eigen::Quaterniond(Tp * bs.R_PB_rest.toRotationMatrix() * Tb).normalized());
    for (int k = 0; k < bs.num_dofs; ++k) {
      const int j = bs.first_dof + k;
      const DofSpec& d = m.dofs()[size_t(j)];
      const bool keep = d.axis == out.reflected_axis[size_t(b)];
      out.dof_sign[size_t(j)] = keep ? 1.0 : -1.0;
      to.limits[size_t(j)] = keep ? Eigen::Vector2d(d.lower, d.upper) : Eigen::Vector2d(-d.upper, -d.lower);
    }
  }
  for (const MarkerSpec& mk : m.markers()) to.p_BM.push_back(T[size_t(mk.bone)] * mk.p_BM);
  for (const SensorSpec& s : m.sensors()) {
    const Eigen::Matrix3d& Tb = T[size_t(s.bone)];
    to.R_BS.push_back(Eigen::Quaterniond(Tb * s.R_BS.toRotationMatrix() * Tb).normalized());
  }
  to.comment = "Mirror image of hand model " + m.name() + " (a " + m.hand_side() + " hand)" +
               (o.source.empty() ? std::string() : " from " + o.source) +
               ", written by fingertrack model mirror.\n"
               "Points in H reflect through the plane across the width axis at the wrist; per bone, the joint\n"
               "frame axis most parallel to that axis is reflected, so DoFs about it keep their sign and the\n"
               "others change sign (limits [-upper, -lower]). Format: configs/hand/README.md.";
  out.toml = hand_model_to_toml(m, to);
  out.model = HandModel::parse(out.toml, "mirrored model " + to.name);
  return out;
}

std::string MirroredModel::to_text() const {
  std::string s = "mirrored into " + model.name() + " (" + model.hand_side() + " hand): " +
                  std::to_string(model.num_bones()) + " bones, " + std::to_string(model.num_markers()) +
                  " markers, " + std::to_string(model.num_sensors()) + " sensors\n";
  std::string flipped;
  int n = 0;
  for (int j = 0; j < model.num_dofs(); ++j)
    if (dof_sign[size_t(j)] < 0) {
      flipped += std::string(n++ ? ", " : "") + model.dofs()[size_t(j)].name;
    }
  s += "  DoFs that change sign (the same pose mirrored; limits [-upper, -lower]): " +
       (n ? flipped : std::string("none")) + "\n";
  return s;
}

}  // namespace fingertrack::hand
