// Calibration pieces that do not touch Ceres: scale layout, geometry from calibration
// values, root pose from the alignment markers, and the choice of frames.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "chain_cost.h"
#include "fingertrack/core/alignment.h"
#include "fingertrack/core/error.h"
#include "fingertrack/fusion/calibration.h"

namespace fingertrack::fusion {

ScaleLayout ScaleLayout::make(const hand::HandModel& model, ScaleMode mode) {
  ScaleLayout l;
  l.mode = mode;
  l.bone_group.assign(size_t(model.num_bones()), -1);
  if (mode == ScaleMode::kNone) return l;
  std::map<std::string, int> index;
  for (int b = 0; b < model.num_bones(); ++b) {
    const hand::BoneSpec& bone = model.bones()[size_t(b)];
    if (bone.parent < 0) continue;
    if (model.bones()[size_t(bone.parent)].parent < 0) {
      l.palm = true;
      continue;
    }
    std::string key = bone.name;
    if (mode == ScaleMode::kPerFinger && !bone.finger.empty()) key = bone.finger;
    auto it = index.find(key);
    if (it == index.end()) {
      it = index.emplace(key, l.num_groups()).first;
      l.group_names.push_back(key);
    }
    l.bone_group[size_t(b)] = it->second;
  }
  return l;
}

HandGeometry make_geometry(const hand::HandModel& model, const ScaleLayout& layout, double palm_length,
                           double palm_width, const std::vector<double>& group_scales,
                           const std::vector<Eigen::Vector3d>& marker_offsets,
                           const std::vector<Eigen::Vector3d>& mount_corrections) {
  HandGeometry g = HandGeometry::from_model(model);
  detail::PalmAxes axes{model.length_axis_H(), model.width_axis_H()};
  for (int b = 0; b < model.num_bones(); ++b) {
    const hand::BoneSpec& bone = model.bones()[size_t(b)];
    if (bone.parent < 0) continue;
    if (model.bones()[size_t(bone.parent)].parent < 0) {
      if (layout.palm) g.offset_P[size_t(b)] = detail::palm_scaled(bone.offset_P, axes, palm_length, palm_width);
    } else if (layout.bone_group[size_t(b)] >= 0) {
      g.offset_P[size_t(b)] = bone.offset_P * group_scales[size_t(layout.bone_group[size_t(b)])];
    }
  }
  for (int m = 0; m < model.num_markers(); ++m) {
    const hand::MarkerSpec& mk = model.markers()[size_t(m)];
    Eigen::Vector3d p = mk.p_BM;
    if (layout.palm && model.bones()[size_t(mk.bone)].parent < 0)
      p = detail::palm_scaled(mk.p_BM, axes, palm_length, palm_width);
    if (!marker_offsets.empty()) p += marker_offsets[size_t(m)];
    g.p_BM[size_t(m)] = p;
  }
  if (!mount_corrections.empty()) {
    for (int s = 0; s < model.num_sensors(); ++s) {
      const Eigen::Vector3d& c = mount_corrections[size_t(s)];
      g.R_BS[size_t(s)] = (g.R_BS[size_t(s)] * Eigen::Quaterniond(core::exp_so3(c))).normalized();
    }
  }
  return g;
}

bool root_from_alignment(const hand::HandModel& model, const HandGeometry& g, const double* p_W,
                         const uint8_t* visible, Eigen::Isometry3d* X_WH) {
  Eigen::Matrix3Xd rest;
  const std::vector<double> zeros(size_t(model.num_dofs()), 0.0);
  geometry_fk(model, g, Eigen::Isometry3d::Identity(), zeros.data(), nullptr, &rest, nullptr);
  std::vector<double> src, dst;
  for (int m : model.alignment_markers()) {
    if (!visible[m]) continue;
    for (int c = 0; c < 3; ++c) {
      src.push_back(rest(c, m));
      dst.push_back(p_W[3 * m + c]);
    }
  }
  const int n = int(src.size() / 3);
  if (n < 3) return false;
  core::Alignment al;
  if (core::align_points(src.data(), dst.data(), nullptr, n, core::AlignOptions{}, &al) != core::AlignStatus::kOk)
    return false;
  X_WH->setIdentity();
  X_WH->linear() = al.R;
  X_WH->translation() = al.t;
  return true;
}

std::vector<int64_t> select_pose_frames(const FusionInput& in, const hand::HandModel& model, int count) {
  const std::vector<int> align = model.alignment_markers();
  const HandGeometry g = HandGeometry::from_model(model);
  std::vector<int64_t> cand;
  for (int64_t t = in.pose_begin; t < in.pose_end && int(align.size()) >= 3; ++t) {
    bool ok = true;
    for (int m : align) ok = ok && in.visibility(t)[m];
    Eigen::Isometry3d X;  // calibration starts each frame from this root pose
    if (ok && root_from_alignment(model, g, in.markers(t), in.visibility(t), &X)) cand.push_back(t);
  }
  if (int(cand.size()) <= count) return cand;
  std::vector<int64_t> out;
  for (int k = 0; k < count; ++k)
    out.push_back(cand[size_t((2 * k + 1) * int64_t(cand.size()) / (2 * count))]);
  return out;
}

std::vector<int64_t> select_calibration_frames(const FusionInput& in, const hand::HandModel& model,
                                               const CalibrationOptions& options,
                                               int* min_visible, std::string* note) {
  const int M = in.num_markers;
  const std::vector<int> align = model.alignment_markers();
  std::vector<int> count(size_t(in.num_frames), -1);  // -1: an alignment marker is missing
  for (int64_t t = 0; t < in.num_frames; ++t) {
    const uint8_t* v = in.visibility(t);
    bool ok = int(align.size()) >= 3;
    for (int m : align) ok = ok && v[m];
    if (!ok) continue;
    int c = 0;
    for (int m = 0; m < M; ++m) c += v[m];
    count[size_t(t)] = c;
  }
  std::vector<int64_t> cand;
  int level = M;
  for (; level >= std::max(M - 2, int(align.size())); --level) {
    cand.clear();
    for (int64_t t = 0; t < in.num_frames; ++t)
      if (count[size_t(t)] >= level) cand.push_back(t);
    if (int(cand.size()) >= options.min_frames) break;
  }
  if (int(cand.size()) < options.min_frames) {
    if (note) {
      *note = "only " + std::to_string(cand.size()) + " frames have the alignment markers and at least " +
              std::to_string(std::max(M - 2, int(align.size()))) + " of " + std::to_string(M) +
              " markers visible (need " + std::to_string(options.min_frames) + ")";
    }
    return {};
  }
  if (min_visible) *min_visible = level;

  // Features: markers in the hand frame (shape) and the hand orientation (scaled so that
  // 1 rad of orientation weighs like 5 cm of marker displacement).
  const HandGeometry g = HandGeometry::from_model(model);
  Eigen::Matrix3Xd rest;
  const std::vector<double> zeros(size_t(model.num_dofs()), 0.0);
  geometry_fk(model, g, Eigen::Isometry3d::Identity(), zeros.data(), nullptr, &rest, nullptr);
  const int D = 3 * M + 9;
  Eigen::MatrixXd F(D, Eigen::Index(cand.size()));
  for (size_t i = 0; i < cand.size(); ++i) {
    const int64_t t = cand[i];
    Eigen::Isometry3d X;
    const bool ok = root_from_alignment(model, g, in.markers(t), in.visibility(t), &X);
    FT_ASSERT(ok, "alignment markers visible but no root pose at frame ", t);
    const double* p = in.markers(t);
    for (int m = 0; m < M; ++m) {
      Eigen::Vector3d h = rest.col(m);
      if (in.visibility(t)[m]) h = X.inverse() * Eigen::Vector3d(p[3 * m], p[3 * m + 1], p[3 * m + 2]);
      F.block<3, 1>(3 * m, Eigen::Index(i)) = h;
    }
    const Eigen::Matrix3d R = X.linear();
    for (int k = 0; k < 9; ++k) F(3 * M + k, Eigen::Index(i)) = 0.05 * R.data()[k];
  }
  const Eigen::VectorXd mean = F.rowwise().mean();
  std::vector<double> dmin(cand.size(), std::numeric_limits<double>::infinity());
  std::vector<uint8_t> blocked(cand.size(), 0);
  std::vector<int64_t> chosen;
  size_t next = 0;
  double best = -1;
  for (size_t i = 0; i < cand.size(); ++i) {
    const double d = (F.col(Eigen::Index(i)) - mean).squaredNorm();
    if (d > best) { best = d; next = i; }
  }
  const double spacing = options.min_frame_spacing_s;
  while (int(chosen.size()) < options.num_frames) {
    chosen.push_back(cand[next]);
    const double tc = in.time[size_t(cand[next])];
    best = -1;
    size_t arg = cand.size();
    for (size_t i = 0; i < cand.size(); ++i) {
      if (blocked[i]) continue;
      if (std::abs(in.time[size_t(cand[i])] - tc) < spacing || i == next) {
        blocked[i] = 1;
        continue;
      }
      dmin[i] = std::min(dmin[i], (F.col(Eigen::Index(i)) - F.col(Eigen::Index(next))).squaredNorm());
      if (dmin[i] > best) { best = dmin[i]; arg = i; }
    }
    if (arg == cand.size()) break;
    next = arg;
  }
  std::sort(chosen.begin(), chosen.end());
  if (int(chosen.size()) < options.min_frames) {
    if (note) {
      *note = "only " + std::to_string(chosen.size()) + " well-observed frames lie " +
              std::to_string(spacing) + " s apart (need " + std::to_string(options.min_frames) + ")";
    }
    return {};
  }
  if (note) {
    *note = std::to_string(chosen.size()) + " frames chosen from " + std::to_string(cand.size()) +
            " with >= " + std::to_string(level) + " of " + std::to_string(M) + " markers visible";
  }
  return chosen;
}

}  // namespace fingertrack::fusion
