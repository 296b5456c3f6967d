#include "fingertrack/fusion/geometry.h"

#include <cmath>

#include "fingertrack/core/error.h"
#include "fingertrack/core/rotation.h"
#include "fingertrack/core/units.h"

namespace fingertrack::fusion {

HandGeometry HandGeometry::from_model(const hand::HandModel& model) {
  HandGeometry g;
  for (const hand::BoneSpec& b : model.bones()) g.offset_P.push_back(b.offset_P);
  for (const hand::MarkerSpec& m : model.markers()) g.p_BM.push_back(m.p_BM);
  for (const hand::SensorSpec& s : model.sensors()) g.R_BS.push_back(s.R_BS.normalized());
  return g;
}

void geometry_fk(const hand::HandModel& model, const HandGeometry& g, const Eigen::Isometry3d& X_WH,
                 const double* angles, std::vector<Eigen::Matrix3d>* R_WB_out,
                 Eigen::Matrix3Xd* p_WM, std::vector<Eigen::Quaterniond>* R_WS) {
  const int nb = model.num_bones();
  FT_ASSERT(int(g.offset_P.size()) == nb && int(g.p_BM.size()) == model.num_markers() &&
                int(g.R_BS.size()) == model.num_sensors(),
            "geometry does not match the hand model");
  // Small fixed-size scratch on the stack: the hand models have at most 32 bones.
  constexpr int kMax = 64;
  FT_ASSERT(nb <= kMax, "hand model has ", nb, " bones, at most ", kMax, " supported");
  Eigen::Matrix3d R[kMax];
  Eigen::Vector3d p[kMax];
  const auto& bones = model.bones();
  const auto& dofs = model.dofs();
  for (int b = 0; b < nb; ++b) {
    const hand::BoneSpec& bone = bones[size_t(b)];
    if (bone.parent < 0) {
      R[b] = X_WH.linear();
      p[b] = X_WH.translation();
      continue;
    }
    const Eigen::Matrix3d& R_WP = R[bone.parent];
    p[b] = p[bone.parent] + R_WP * g.offset_P[size_t(b)];
    Eigen::Matrix3d Rb = R_WP * bone.R_PB_rest.toRotationMatrix();
    for (int d = 0; d < bone.num_dofs; ++d) {
      const int k = bone.first_dof + d;
      Rb = Rb * core::axis_rotation(dofs[size_t(k)].axis, angles[k]);
    }
    R[b] = Rb;
  }
  if (R_WB_out) {
    R_WB_out->resize(size_t(nb));
    for (int b = 0; b < nb; ++b) (*R_WB_out)[size_t(b)] = R[b];
  }
  if (p_WM) {
    p_WM->resize(3, model.num_markers());
    for (int i = 0; i < model.num_markers(); ++i) {
      const int b = model.markers()[size_t(i)].bone;
      p_WM->col(i) = p[b] + R[b] * g.p_BM[size_t(i)];
    }
  }
  if (R_WS) {
    R_WS->resize(size_t(model.num_sensors()));
    for (int s = 0; s < model.num_sensors(); ++s) {
      const int b = model.sensors()[size_t(s)].bone;
      (*R_WS)[size_t(s)] = (Eigen::Quaterniond(R[b]) * g.R_BS[size_t(s)]).normalized();
    }
  }
}

double heading_of(const Eigen::Quaterniond& R, int up_axis) {
  // Swing-twist: the twist about axis a has quaternion (w, (v.a) a) normalized.
  const Eigen::Quaterniond q = R.normalized();
  const double va = q.vec()[up_axis];
  double angle = 2.0 * std::atan2(va, q.w());
  if (angle > core::kPi) angle -= 2.0 * core::kPi;
  if (angle <= -core::kPi) angle += 2.0 * core::kPi;
  return angle;
}

void estimate_headings(const hand::HandModel& model, const HandGeometry& g, int up_axis,
                       const Eigen::Isometry3d& X_WH, const double* angles, const double* q_obs,
                       double* shared, double* head) {
  std::vector<Eigen::Quaterniond> R_WS;
  geometry_fk(model, g, X_WH, angles, nullptr, nullptr, &R_WS);
  const int S = model.num_sensors();
  if (S == 0) {
    *shared = 0.0;
    return;
  }
  int ref = 0;
  for (int s = 0; s < S; ++s) {
    if (model.bones()[size_t(model.sensors()[size_t(s)].bone)].parent < 0) {
      ref = s;
      break;
    }
  }
  auto heading = [&](int s) {
    const Eigen::Quaterniond obs = core::quat_from_wxyz(q_obs + 4 * s).normalized();
    return heading_of(obs * R_WS[size_t(s)].conjugate(), up_axis);
  };
  *shared = heading(ref);
  for (int s = 0; s < S; ++s) head[s] = std::remainder(heading(s) - *shared, 2.0 * core::kPi);
}

}  // namespace fingertrack::fusion
