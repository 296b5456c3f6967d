// The calibration problem: chosen frames' poses + subject geometry in one Ceres solve.
#include "fingertrack/fusion/calibration.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>

#include "chain_cost.h"
#include "fingertrack/core/error.h"
#include "fingertrack/core/log.h"
#include "fingertrack/core/units.h"
#include "fingertrack/fusion/glove_angles.h"

namespace fingertrack::fusion {
namespace {

// Unknowns of one chosen frame; addresses stay fixed once the vector is sized.
struct FrameVars {
  int64_t frame = 0;
  double t[3] = {0, 0, 0};
  double q[4] = {1, 0, 0, 0};  // (w, x, y, z)
  std::vector<double> angles;
  double shared = 0.0;
  std::vector<double> head;
};

// Global unknowns (the subject's geometry); Ceres holds their addresses.
struct GlobalVars {
  double palm[2] = {1.0, 1.0};
  std::vector<double> groups, deltas, mounts;
};

// What every step of the problem reads.
struct Setup {
  const FusionInput& in;
  const hand::HandModel& model;
  const FusionOptions& options;
  const CalibrationOptions& co;
  const HandGeometry base;
  const ScaleLayout& layout;
  int J, M, S;
};

// Chains and their scale groups (deduplicated per residual: Ceres forbids a block twice).
struct MarkerPlan {
  detail::Chain chain;
  std::vector<int> groups;  // global group of each local scale block
  bool on_root, with_palm;
};

// Prior targets and weights: the cost functions keep pointers to them until the solves end.
struct PriorWeights {
  std::vector<double> angle_w, zeros_j, pose_w;
  double w_head = 1.0;  // 1 rad
  double w_scale3[3], w_delta[3], w_mount[3];
};

constexpr double kZeros[3] = {0, 0, 0};
constexpr double kOnes[3] = {1, 1, 1};

Eigen::Isometry3d pose_of(const FrameVars& f) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Quaterniond(f.q[0], f.q[1], f.q[2], f.q[3]).normalized().toRotationMatrix();
  X.translation() = Eigen::Vector3d(f.t[0], f.t[1], f.t[2]);
  return X;
}

// Per-frame unknowns, initialized from the alignment markers and the glove.
std::vector<FrameVars> initial_frames(const Setup& u, const std::vector<int64_t>& chosen) {
  const int K = int(chosen.size());
  std::vector<FrameVars> fv(static_cast<size_t>(K));
  GloveAngleSolver glove_solver(u.model, u.base.R_BS);
  for (int k = 0; k < K; ++k) {
    FrameVars& f = fv[size_t(k)];
    f.frame = chosen[size_t(k)];
    f.angles.assign(size_t(u.J), 0.0);
    f.head.assign(size_t(u.S), 0.0);
    Eigen::Isometry3d X;
    const bool ok = root_from_alignment(u.model, u.base, u.in.markers(f.frame), u.in.visibility(f.frame), &X);
    FT_ASSERT(ok, "chosen calibration frame ", f.frame, " has no root pose");
    if (u.S > 0) glove_solver.solve(u.in.glove(f.frame), f.angles.data());
    u.model.clamp_to_limits(f.angles.data());
    Eigen::Quaterniond q(X.linear());
    f.q[0] = q.w(); f.q[1] = q.x(); f.q[2] = q.y(); f.q[3] = q.z();
    for (int c = 0; c < 3; ++c) f.t[c] = X.translation()[c];
    if (u.S > 0) estimate_headings(u.model, u.base, u.options.up_axis, X, f.angles.data(), u.in.glove(f.frame), &f.shared, f.head.data());
  }
  return fv;
}

std::vector<MarkerPlan> marker_plans(const Setup& u) {
  std::vector<MarkerPlan> plans(static_cast<size_t>(u.M));
  for (int m = 0; m < u.M; ++m) {
    MarkerPlan& p = plans[size_t(m)];
    const int bone = u.model.markers()[size_t(m)].bone;
    p.chain = detail::make_chain(u.model, u.base, bone);
    p.on_root = u.model.bones()[size_t(bone)].parent < 0;
    p.with_palm = u.layout.palm && (p.on_root || !p.chain.links.empty());
    for (detail::ChainLink& l : p.chain.links) {
      const int grp = u.layout.bone_group[size_t(l.bone)];
      if (l.palm || grp < 0) continue;
      auto it = std::find(p.groups.begin(), p.groups.end(), grp);
      l.scale_block = int(it - p.groups.begin());
      if (it == p.groups.end()) p.groups.push_back(grp);
    }
  }
  return plans;
}

// Each frame's pose and angle blocks (within the joint limits), its marker and sensor residuals.
void add_data_terms(const Setup& u, const std::vector<MarkerPlan>& plans, ceres::LossFunction* marker_loss,
                    ceres::LossFunction* glove_loss, std::vector<FrameVars>* fv, GlobalVars* gv,
                    ceres::Problem* problem) {
  const Eigen::VectorXd lo = u.model.lower_limits(), hi = u.model.upper_limits();
  const detail::PalmAxes axes{u.model.length_axis_H(), u.model.width_axis_H()};
  std::vector<detail::Chain> sensor_chains;
  for (int s = 0; s < u.S; ++s)
    sensor_chains.push_back(detail::make_chain(u.model, u.base, u.model.sensors()[size_t(s)].bone));
  const double inv_marker = 1.0 / u.options.marker_sigma_m;
  const double inv_glove = 1.0 / u.options.glove_sigma_rad;
  std::vector<double*> blocks;
  for (FrameVars& f : *fv) {
    problem->AddParameterBlock(f.t, 3);
    problem->AddParameterBlock(f.q, 4, new ceres::QuaternionManifold);
    for (const hand::BoneSpec& b : u.model.bones()) {
      if (b.num_dofs == 0) continue;
      double* a = f.angles.data() + b.first_dof;
      problem->AddParameterBlock(a, b.num_dofs);
      for (int d = 0; d < b.num_dofs; ++d) {
        problem->SetParameterLowerBound(a, d, lo[b.first_dof + d]);
        problem->SetParameterUpperBound(a, d, hi[b.first_dof + d]);
      }
    }
    const double* obs = u.in.markers(f.frame);
    const uint8_t* vis = u.in.visibility(f.frame);
    for (int m = 0; m < u.M; ++m) {
      if (!vis[m]) continue;
      const MarkerPlan& p = plans[size_t(m)];
      auto* cost = new detail::MarkerCost(p.chain, u.base.p_BM[size_t(m)], p.on_root, axes, p.with_palm,
                                          int(p.groups.size()), u.co.marker_offsets, obs + 3 * m, nullptr,
                                          inv_marker);
      blocks.assign({f.t, f.q});
      for (const detail::ChainLink& l : p.chain.links)
        if (l.num_dofs > 0) blocks.push_back(f.angles.data() + l.first_dof);
      if (p.with_palm) blocks.push_back(gv->palm);
      for (int grp : p.groups) blocks.push_back(&gv->groups[size_t(grp)]);
      if (u.co.marker_offsets) blocks.push_back(&gv->deltas[size_t(3 * m)]);
      problem->AddResidualBlock(cost, marker_loss, blocks);
    }
    for (int s = 0; s < u.S; ++s) {
      auto* cost = new detail::SensorCost(sensor_chains[size_t(s)], u.base.R_BS[size_t(s)], 2, u.co.mounting,
                                          u.options.up_axis, u.in.glove(f.frame) + 4 * s, inv_glove);
      blocks.assign({f.q});
      for (const detail::ChainLink& l : sensor_chains[size_t(s)].links)
        if (l.num_dofs > 0) blocks.push_back(f.angles.data() + l.first_dof);
      blocks.push_back(&f.shared);
      blocks.push_back(&f.head[size_t(s)]);
      if (u.co.mounting) blocks.push_back(&gv->mounts[size_t(3 * s)]);
      problem->AddResidualBlock(cost, glove_loss, blocks);
    }
  }
}

PriorWeights prior_weights(const Setup& u, size_t pose_frames) {
  // The pull of the angles toward the rest pose only where the data leave them free, i.e.
  // without the glove (9 markers for 26 angles). With the glove every angle is measured up
  // to its mounting, and an angle prior would bias the mountings along the directions
  // only the mounting / marker-offset priors decide (a distal sensor about its flexion
  // axis): summed over the frames it outweighed them and dragged the flexion mountings
  // 5-20 deg off, with the scales trading against them (measured on simulated S1).
  PriorWeights w;
  const double w_angle_prior = 1.0 / u.options.angle_prior_sigma_rad;
  w.angle_w.assign(size_t(std::max(u.J, 1)), w_angle_prior);
  w.zeros_j.assign(size_t(std::max(u.J, 1)), 0.0);
  const double w_pose = pose_frames == 0 ? 0.0 : 1.0 / (u.co.pose_sigma_rad * std::sqrt(double(pose_frames)));
  w.pose_w.assign(size_t(std::max(u.J, 1)), w_pose);
  const double w_scale = 1.0 / u.co.scale_sigma;
  const double w_delta = 1.0 / u.co.marker_offset_sigma_m, w_mount = 1.0 / u.co.mounting_sigma_rad;
  for (int i = 0; i < 3; ++i) {
    w.w_scale3[i] = w_scale;
    w.w_delta[i] = w_delta;
    w.w_mount[i] = w_mount;
  }
  return w;
}

// Per-frame priors. The weak per-sensor heading prior fixes the split shared / per sensor,
// which the random walks alone leave free by a constant.
void add_frame_priors(const Setup& u, const std::vector<int64_t>& pose, const PriorWeights& w,
                      std::vector<FrameVars>* fv, ceres::Problem* problem) {
  for (size_t k = 0; k < fv->size(); ++k) {
    FrameVars& f = (*fv)[k];
    const bool in_pose = std::binary_search(pose.begin(), pose.end(), f.frame);
    for (const hand::BoneSpec& b : u.model.bones()) {
      if (b.num_dofs == 0) continue;
      if (u.S == 0)
        problem->AddResidualBlock(new detail::DiagonalPrior(b.num_dofs, w.zeros_j.data(), w.angle_w.data()),
                                  nullptr, f.angles.data() + b.first_dof);
      if (in_pose)  // the rest pose is all angles 0
        problem->AddResidualBlock(new detail::DiagonalPrior(b.num_dofs, w.zeros_j.data(), w.pose_w.data()),
                                  nullptr, f.angles.data() + b.first_dof);
    }
    for (int s = 0; s < u.S; ++s)
      problem->AddResidualBlock(new detail::DiagonalPrior(1, kZeros, &w.w_head), nullptr, &f.head[size_t(s)]);
    if (k > 0 && u.S > 0) {
      FrameVars& g = (*fv)[k - 1];
      const double dt = std::max(u.in.time[size_t(f.frame)] - u.in.time[size_t(g.frame)], 1e-3);
      const double ws = 1.0 / (u.options.shared_heading_walk_rad_per_sqrt_s * std::sqrt(dt));
      const double wh = 1.0 / (u.options.heading_walk_rad_per_sqrt_s * std::sqrt(dt));
      problem->AddResidualBlock(new detail::DifferencePrior(ws), nullptr, &g.shared, &f.shared);
      for (int s = 0; s < u.S; ++s)
        problem->AddResidualBlock(new detail::DifferencePrior(wh), nullptr, &g.head[size_t(s)], &f.head[size_t(s)]);
    }
  }
}

// Priors of the geometry's unknowns; returns the blocks stage 1 holds constant.
std::vector<double*> add_geometry_priors(const Setup& u, const PriorWeights& w, GlobalVars* gv,
                                         ceres::Problem* problem) {
  std::vector<double*> globals;
  auto add_scale = [&](double* x, int n) {
    if (!problem->HasParameterBlock(x)) return;  // no residual uses it
    problem->AddResidualBlock(new detail::DiagonalPrior(n, kOnes, w.w_scale3), nullptr, x);
    for (int i = 0; i < n; ++i) {
      problem->SetParameterLowerBound(x, i, kMinBoneScale);
      problem->SetParameterUpperBound(x, i, kMaxBoneScale);
    }
    globals.push_back(x);
  };
  if (u.layout.palm) add_scale(gv->palm, 2);
  for (double& g : gv->groups) add_scale(&g, 1);
  if (u.co.marker_offsets) {
    for (int m = 0; m < u.M; ++m) {
      double* x = &gv->deltas[size_t(3 * m)];
      if (!problem->HasParameterBlock(x)) continue;
      problem->AddResidualBlock(new detail::DiagonalPrior(3, kZeros, w.w_delta), nullptr, x);
      globals.push_back(x);
    }
  }
  if (u.co.mounting) {
    for (int s = 0; s < u.S; ++s) {
      double* x = &gv->mounts[size_t(3 * s)];
      problem->AddResidualBlock(new detail::DiagonalPrior(3, kZeros, w.w_mount), nullptr, x);
      globals.push_back(x);
    }
  }
  return globals;
}

// Marker RMS with the model geometry (after stage 1), for the report.
double model_geometry_marker_rms(const Setup& u, const std::vector<FrameVars>& fv) {
  double rms0 = 0;
  int n = 0;
  for (const FrameVars& f : fv) {
    const Eigen::Isometry3d X = pose_of(f);
    Eigen::Matrix3Xd p;
    geometry_fk(u.model, u.base, X, f.angles.data(), nullptr, &p, nullptr);
    for (int m = 0; m < u.M; ++m) {
      if (!u.in.visibility(f.frame)[m]) continue;
      const double* o = u.in.markers(f.frame) + 3 * m;
      rms0 += (p.col(m) - Eigen::Vector3d(o[0], o[1], o[2])).squaredNorm();
      ++n;
    }
  }
  return n ? std::sqrt(rms0 / n) : 0.0;
}

// Stage 1: poses with the model geometry (the geometry's unknowns are poorly conditioned
// until the poses are roughly right); stage 2: everything. False when stage 2 failed.
bool solve_two_stages(const Setup& u, const std::vector<double*>& globals, const std::vector<FrameVars>& fv,
                      ceres::Problem* problem, CalibrationResult* res) {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  // Eigen's sparse Cholesky: SuiteSparse would call OpenBLAS-OpenMP, whose threads spin
  // longer than these small factorizations take.
  so.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  so.function_tolerance = 1e-8;
  so.max_num_iterations = std::min(20, u.co.max_iterations);
  ceres::Solver::Summary sum;
  for (double* x : globals) problem->SetParameterBlockConstant(x);
  ceres::Solve(so, problem, &sum);
  res->iterations = int(sum.iterations.size());
  res->initial_marker_rms_m = model_geometry_marker_rms(u, fv);
  for (double* x : globals) problem->SetParameterBlockVariable(x);
  so.max_num_iterations = u.co.max_iterations;
  ceres::Solve(so, problem, &sum);
  res->iterations += int(sum.iterations.size());
  if (!sum.IsSolutionUsable()) {
    res->message = "calibration failed (" + sum.message + "); model geometry used";
    return false;
  }
  return true;
}

// The solved geometry, the frames and the residuals under it.
void store_results(const Setup& u, const GlobalVars& gv, const std::vector<FrameVars>& fv, CalibrationResult* res) {
  const int M = u.M, S = u.S;
  res->ran = true;
  res->palm_length_scale = gv.palm[0];
  res->palm_width_scale = gv.palm[1];
  res->group_scales = gv.groups;
  std::vector<double> scales = gv.groups;
  scales.insert(scales.end(), {gv.palm[0], gv.palm[1]});
  for (double v : scales)
    if (v <= kMinBoneScale * 1.002 || v >= kMaxBoneScale * 0.998) res->scale_on_bound = v;
  for (int m = 0; m < M; ++m) res->marker_offsets_m[size_t(m)] = Eigen::Vector3d(gv.deltas[size_t(3 * m)], gv.deltas[size_t(3 * m + 1)], gv.deltas[size_t(3 * m + 2)]);
  for (int s = 0; s < S; ++s) res->mount_rotvec[size_t(s)] = Eigen::Vector3d(gv.mounts[size_t(3 * s)], gv.mounts[size_t(3 * s + 1)], gv.mounts[size_t(3 * s + 2)]);
  res->geometry = make_geometry(u.model, u.layout, gv.palm[0], gv.palm[1], gv.groups, res->marker_offsets_m,
                                S > 0 ? res->mount_rotvec : std::vector<Eigen::Vector3d>{});
  double se_m = 0, se_g = 0;
  int nm = 0, ng = 0;
  for (const FrameVars& f : fv) {
    CalibrationFrame cf;
    cf.frame = f.frame;
    cf.X_WH.linear() = Eigen::Quaterniond(f.q[0], f.q[1], f.q[2], f.q[3]).normalized().toRotationMatrix();
    cf.X_WH.translation() = Eigen::Vector3d(f.t[0], f.t[1], f.t[2]);
    cf.angles = f.angles;
    cf.shared_heading = f.shared;
    cf.headings = f.head;
    Eigen::Matrix3Xd p;
    std::vector<Eigen::Quaterniond> R_WS;
    geometry_fk(u.model, res->geometry, cf.X_WH, f.angles.data(), nullptr, &p, S > 0 ? &R_WS : nullptr);
    for (int m = 0; m < M; ++m) {
      if (!u.in.visibility(f.frame)[m]) continue;
      const double* o = u.in.markers(f.frame) + 3 * m;
      se_m += (p.col(m) - Eigen::Vector3d(o[0], o[1], o[2])).squaredNorm();
      ++nm;
    }
    for (int s = 0; s < S; ++s) {
      const Eigen::Quaterniond h(Eigen::AngleAxisd(f.shared + f.head[size_t(s)], Eigen::Vector3d::Unit(u.options.up_axis)));
      const double a = core::rotation_angle_between(h * R_WS[size_t(s)], core::quat_from_wxyz(u.in.glove(f.frame) + 4 * s));
      se_g += a * a;
      ++ng;
    }
    res->frames.push_back(std::move(cf));
  }
  res->marker_rms_m = nm ? std::sqrt(se_m / nm) : 0.0;
  res->glove_rms_rad = ng ? std::sqrt(se_g / ng) : 0.0;
}

}  // namespace

std::string calibration_misfit(const CalibrationResult& c, double max_change) {
  if (!c.ran) return "";
  std::string s;
  char buf[96];
  const auto add = [&](const std::string& name, double v) {
    if (!(std::abs(v - 1.0) > max_change)) return;
    std::snprintf(buf, sizeof buf, "%s%s x%.2f", s.empty() ? "" : ", ", name.c_str(), v);
    s += buf;
  };
  add("palm length", c.palm_length_scale);
  add(s.empty() ? "palm width" : "width", c.palm_width_scale);
  for (size_t g = 0; g < c.group_scales.size() && g < c.layout.group_names.size(); ++g)
    add(c.layout.group_names[g], c.group_scales[g]);
  if (s.empty()) return s;
  std::snprintf(buf, sizeof buf, " (%.1f mm marker RMS with the model, %.1f mm calibrated)", c.initial_marker_rms_m * 1e3,
                c.marker_rms_m * 1e3);
  return s + buf;
}

CalibrationResult calibrate(const FusionInput& in, const hand::HandModel& model,
                            const FusionOptions& options) {
  options.validate();
  const CalibrationOptions& co = options.calibration;
  const auto clock0 = std::chrono::steady_clock::now();
  CalibrationResult res;
  res.layout = ScaleLayout::make(model, co.enabled ? co.scale_mode : ScaleMode::kNone);
  res.geometry = HandGeometry::from_model(model);
  res.group_scales.assign(size_t(res.layout.num_groups()), 1.0);
  res.marker_offsets_m.assign(size_t(model.num_markers()), Eigen::Vector3d::Zero());
  res.mount_rotvec.assign(size_t(model.num_sensors()), Eigen::Vector3d::Zero());
  if (!co.enabled) {
    res.message = "calibration disabled: model geometry used";
    return res;
  }
  std::string note;
  std::vector<int64_t> chosen = select_calibration_frames(in, model, co, &res.min_visible_used, &note);
  if (chosen.empty()) {
    res.message = "calibration skipped: " + note + "; model geometry used";
    return res;
  }
  // The pose frames join the chosen ones (time order matters for the heading walks).
  const std::vector<int64_t> pose =
      co.use_pose && in.has_pose() ? select_pose_frames(in, model, co.pose_frames) : std::vector<int64_t>{};
  chosen.insert(chosen.end(), pose.begin(), pose.end());
  std::sort(chosen.begin(), chosen.end());
  chosen.erase(std::unique(chosen.begin(), chosen.end()), chosen.end());
  res.pose_frames_used = int(pose.size());
  if (!pose.empty()) note += " + " + std::to_string(pose.size()) + " frames of the calibration pose";
  const Setup u{in,
                model,
                options,
                co,
                HandGeometry::from_model(model),
                res.layout,
                model.num_dofs(),
                model.num_markers(),
                in.has_glove() ? in.num_sensors : 0};

  GlobalVars gv;
  gv.groups.assign(size_t(u.layout.num_groups()), 1.0);
  gv.deltas.assign(size_t(3 * u.M), 0.0);
  gv.mounts.assign(size_t(3 * u.S), 0.0);
  std::vector<FrameVars> fv = initial_frames(u, chosen);

  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  const auto marker_loss = detail::make_loss(options.marker_loss, options.marker_loss_scale_m / options.marker_sigma_m);
  const auto glove_loss = detail::make_loss(options.glove_loss, options.glove_loss_scale_rad / options.glove_sigma_rad);
  add_data_terms(u, marker_plans(u), marker_loss.get(), glove_loss.get(), &fv, &gv, &problem);
  const PriorWeights weights = prior_weights(u, pose.size());
  add_frame_priors(u, pose, weights, &fv, &problem);
  const std::vector<double*> globals = add_geometry_priors(u, weights, &gv, &problem);
  if (!solve_two_stages(u, globals, fv, &problem, &res)) return res;
  store_results(u, gv, fv, &res);
  res.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - clock0).count();
  res.message = "calibrated on " + note;
  return res;
}

}  // namespace fingertrack::fusion
