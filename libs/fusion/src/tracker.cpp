#include "fingertrack/fusion/tracker.h"

#include <algorithm>
#include <cmath>

#include "chain_cost.h"
#include "fast_cost.h"
#include "fingertrack/core/error.h"
#include "fingertrack/core/rotation.h"

namespace fingertrack::fusion {

const char* to_string(InvalidReason r) {
  switch (r) {
    case InvalidReason::kValid: return "valid";
    case InvalidReason::kFewMarkers: return "too few markers visible";
    case InvalidReason::kAlignmentMissing: return "alignment marker missing";
    case InvalidReason::kMarkerResidual: return "marker residual too large";
    case InvalidReason::kGloveResidual: return "glove residual too large";
    case InvalidReason::kSolverFailed: return "solver failed";
  }
  return "?";
}

namespace {

// Loose heading prior for the first frame of a track: the start state is a guess.
constexpr double kLooseHeadingSigma = 0.5;
constexpr int kFirstFrameIterations = 50;

}  // namespace

struct FrameSolver::Impl {
  const hand::HandModel& model;
  HandGeometry geometry;
  FusionOptions options;
  bool use_glove;
  int J, M, S;
  // Unknowns (addresses fixed: the Ceres problem points at them). heading[0] is the
  // glove's shared heading, heading[1 + s] sensor s's own.
  double t[3] = {0, 0, 0};
  double q[4] = {1, 0, 0, 0};
  std::vector<double> angles;
  std::vector<double> heading;
  // History and the priors' targets.
  bool have_prev = false, have_prev2 = false;
  double t_prev[3], q_prev[4], t_prev2[3], q_prev2[4];
  std::vector<double> angles_prev, angles_prev2;
  double t_pred[3], q_pred[4];
  std::vector<double> angles_pred;
  // Smoothness (toward the prediction) and the rest-pose pull are one quadratic per angle:
  // ws^2 (x - pred)^2 + wp^2 x^2 = (ws^2 + wp^2) (x - target)^2 + const.
  std::vector<double> angles_target, w_angle;
  std::vector<double> heading_prev;
  // Weights (loosened for the first frame of a track).
  double w_t[3], w_q;
  double w_smooth_normal;
  std::vector<double> w_prior;  // per angle
  std::vector<double> w_heading;
  double w_shared_normal, w_head_normal;
  bool first = true;
  // Observations of the current frame.
  std::vector<double> obs_p, obs_q;
  std::vector<uint8_t> obs_vis;
  std::vector<detail::FastSensorCost*> sensor_costs;
  // Problem.
  std::unique_ptr<ceres::LossFunction> marker_loss, glove_loss;
  std::unique_ptr<ceres::Problem> problem;
  ceres::Solver::Options solver;
  ceres::Solver::Summary summary;
  // Scratch for the residual report.
  Eigen::Matrix3Xd p_WM;
  std::vector<Eigen::Quaterniond> R_WS;

  Impl(const hand::HandModel& m, const HandGeometry& g, const FusionOptions& o, bool glove, double fps)
      : model(m), geometry(g), options(o), use_glove(glove) {
    J = m.num_dofs();
    M = m.num_markers();
    S = glove ? m.num_sensors() : 0;
    angles.assign(size_t(J), 0.0);
    angles_prev = angles_prev2 = angles_pred = angles_target = angles;
    heading.assign(size_t(1 + S), 0.0);
    heading_prev = heading;
    obs_p.assign(size_t(3 * M), 0.0);
    obs_vis.assign(size_t(M), 0);
    obs_q.assign(size_t(4 * S), 0.0);
    for (int s = 0; s < S; ++s) obs_q[size_t(4 * s)] = 1.0;
    const double dt = 1.0 / fps, dt2 = dt * dt;
    for (double& w : w_t) w = 1.0 / (o.root_accel_sigma_m_s2 * dt2);
    w_q = 1.0 / (o.root_rot_accel_sigma_rad_s2 * dt2);
    w_smooth_normal = 1.0 / (o.angle_accel_sigma_rad_s2 * dt2);
    for (const hand::DofSpec& d : m.dofs()) {
      // Narrow DoFs (a finger's twist) get a proportionally firmer pull: near full flexion
      // abduction and twist turn about nearly the same axis and only this prior splits them.
      // With the glove only: there the sensors measure the angles and the prior just
      // splits that pair; without it the prior also decides the flexions the fingertip
      // markers leave free (PIP vs DIP), and the firmer pull toward the rest pose made
      // markers-only IK worse (measured: 9.1 -> 9.9 deg with the true geometry on
      // simulated S4, and the eval IK test's motion 25.8 deg).
      double sigma = o.angle_prior_sigma_rad;
      if (o.angle_prior_range_fraction > 0 && S > 0)
        sigma = std::min(sigma, o.angle_prior_range_fraction * std::max(d.upper - d.lower, 1e-3));
      w_prior.push_back(1.0 / sigma);
    }
    w_angle.assign(size_t(J), 0.0);
    w_shared_normal = 1.0 / (o.shared_heading_walk_rad_per_sqrt_s * std::sqrt(dt));
    w_head_normal = 1.0 / (o.heading_walk_rad_per_sqrt_s * std::sqrt(dt));
    w_heading.assign(size_t(1 + S), w_head_normal);
    w_heading[0] = w_shared_normal;
    set_angle_weights(w_smooth_normal);
    build();
    switch (o.linear_solver) {
      case LinearSolver::kSparseNormalCholesky:
        solver.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
        break;
      case LinearSolver::kDenseNormalCholesky:
        solver.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
        break;
      case LinearSolver::kDenseQr:
        solver.linear_solver_type = ceres::DENSE_QR;
        break;
    }
    // Eigen, not LAPACK / SuiteSparse: those call OpenBLAS with OpenMP, whose thread
    // start-up costs more than a whole factorization of these 50 x 50 systems.
    solver.dense_linear_algebra_library_type = ceres::EIGEN;
    solver.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
    solver.max_num_iterations = o.max_iterations;
    solver.function_tolerance = o.function_tolerance;
    solver.num_threads = 1;
    solver.logging_type = ceres::SILENT;
    solver.minimizer_progress_to_stdout = false;
  }

  void set_angle_weights(double w_smooth) {
    const double ws2 = w_smooth * w_smooth;
    for (int k = 0; k < J; ++k) {
      const double wp2 = w_prior[size_t(k)] * w_prior[size_t(k)];
      w_angle[size_t(k)] = std::sqrt(ws2 + wp2);
      angles_target[size_t(k)] = ws2 * angles_pred[size_t(k)] / (ws2 + wp2);
    }
  }

  void build() {
    ceres::Problem::Options po;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem = std::make_unique<ceres::Problem>(po);
    marker_loss = detail::make_loss(options.marker_loss, options.marker_loss_scale_m / options.marker_sigma_m);
    glove_loss = detail::make_loss(options.glove_loss, options.glove_loss_scale_rad / options.glove_sigma_rad);
    problem->AddParameterBlock(t, 3);
    problem->AddParameterBlock(q, 4, new ceres::QuaternionManifold);
    const Eigen::VectorXd lo = model.lower_limits(), hi = model.upper_limits();
    std::vector<int> angle_sizes;
    std::vector<double*> angle_blocks;
    for (const hand::BoneSpec& b : model.bones()) {
      if (b.num_dofs == 0) continue;
      double* a = angles.data() + b.first_dof;
      problem->AddParameterBlock(a, b.num_dofs);
      for (int d = 0; d < b.num_dofs; ++d) {
        problem->SetParameterLowerBound(a, d, lo[b.first_dof + d]);
        problem->SetParameterUpperBound(a, d, hi[b.first_dof + d]);
      }
      angle_sizes.push_back(b.num_dofs);
      angle_blocks.push_back(a);
    }
    // One prior block per bone, not one over all of them: a residual block spanning many
    // parameter blocks makes the sparse normal equations dense.
    for (size_t i = 0; i < angle_blocks.size(); ++i) {
      const int k = int(angle_blocks[i] - angles.data());
      problem->AddResidualBlock(new detail::DiagonalPrior(angle_sizes[i], angles_target.data() + k,
                                                          w_angle.data() + k),
                                nullptr, angle_blocks[i]);
    }
    problem->AddResidualBlock(new detail::DiagonalPrior(3, t_pred, w_t), nullptr, t);
    problem->AddResidualBlock(
        new ceres::AutoDiffCostFunction<detail::RotationPrior, 3, 4>(new detail::RotationPrior{q_pred, &w_q}),
        nullptr, q);
    const double inv_m = 1.0 / options.marker_sigma_m;
    std::vector<double*> blocks;
    for (int m = 0; m < M; ++m) {
      const detail::Chain chain = detail::make_chain(model, geometry, model.markers()[size_t(m)].bone);
      auto* cost = new detail::FastMarkerCost(chain, geometry.p_BM[size_t(m)], &obs_p[size_t(3 * m)],
                                              &obs_vis[size_t(m)], inv_m);
      blocks.assign({t, q});
      for (const detail::ChainLink& l : chain.links)
        if (l.num_dofs > 0) blocks.push_back(angles.data() + l.first_dof);
      problem->AddResidualBlock(cost, marker_loss.get(), blocks);
    }
    if (S == 0) return;
    for (int h = 0; h <= S; ++h) problem->AddParameterBlock(&heading[size_t(h)], 1);
    for (int h = 0; h <= S; ++h)
      problem->AddResidualBlock(new detail::DiagonalPrior(1, &heading_prev[size_t(h)], &w_heading[size_t(h)]),
                                nullptr, &heading[size_t(h)]);
    const double inv_g = 1.0 / options.glove_sigma_rad;
    for (int s = 0; s < S; ++s) {
      const detail::Chain chain = detail::make_chain(model, geometry, model.sensors()[size_t(s)].bone);
      auto* cost = new detail::FastSensorCost(chain, geometry.R_BS[size_t(s)], options.up_axis,
                                              &obs_q[size_t(4 * s)], inv_g);
      sensor_costs.push_back(cost);
      blocks.assign({q});
      for (const detail::ChainLink& l : chain.links)
        if (l.num_dofs > 0) blocks.push_back(angles.data() + l.first_dof);
      blocks.push_back(&heading[0]);
      blocks.push_back(&heading[size_t(1 + s)]);
      problem->AddResidualBlock(cost, glove_loss.get(), blocks);
    }
  }

  // Targets of the smoothness priors and the warm start: constant-velocity prediction.
  void predict() {
    if (have_prev) {
      if (have_prev2) {
        for (int c = 0; c < 3; ++c) t_pred[c] = 2 * t_prev[c] - t_prev2[c];
        for (int k = 0; k < J; ++k)
          angles_pred[size_t(k)] = 2 * angles_prev[size_t(k)] - angles_prev2[size_t(k)];
        const Eigen::Quaterniond a(q_prev2[0], q_prev2[1], q_prev2[2], q_prev2[3]);
        const Eigen::Quaterniond b(q_prev[0], q_prev[1], q_prev[2], q_prev[3]);
        const Eigen::Quaterniond p = (b * (a.conjugate() * b)).normalized();
        q_pred[0] = p.w(); q_pred[1] = p.x(); q_pred[2] = p.y(); q_pred[3] = p.z();
      } else {
        std::copy(t_prev, t_prev + 3, t_pred);
        std::copy(q_prev, q_prev + 4, q_pred);
        angles_pred = angles_prev;
      }
      std::copy(t_pred, t_pred + 3, t);
      std::copy(q_pred, q_pred + 4, q);
      for (int k = 0; k < J; ++k) {
        const hand::DofSpec& d = model.dofs()[size_t(k)];
        angles[size_t(k)] = std::clamp(angles_pred[size_t(k)], d.lower, d.upper);
      }
      heading_prev = heading;
    }
    // (After reset() the state and the targets are already placed.)
    set_angle_weights(first ? w_smooth_normal * 1e-3 : w_smooth_normal);
  }

  void push_history() {
    if (have_prev) {
      std::copy(t_prev, t_prev + 3, t_prev2);
      std::copy(q_prev, q_prev + 4, q_prev2);
      angles_prev2 = angles_prev;
      have_prev2 = true;
    }
    std::copy(t, t + 3, t_prev);
    std::copy(q, q + 4, q_prev);
    angles_prev = angles;
    have_prev = true;
  }
};

FrameSolver::FrameSolver(const hand::HandModel& model, const HandGeometry& geometry,
                         const FusionOptions& options, bool use_glove, double fps)
    : impl_(std::make_unique<Impl>(model, geometry, options, use_glove, fps)) {}

FrameSolver::~FrameSolver() = default;

void FrameSolver::reset(const TrackState& s) {
  Impl& I = *impl_;
  FT_ASSERT(int(s.angles.size()) == I.J, "reset: ", s.angles.size(), " angles for ", I.J, " dofs");
  for (int c = 0; c < 3; ++c) I.t[c] = I.t_pred[c] = s.X_WH.translation()[c];
  Eigen::Quaterniond q(s.X_WH.linear());
  q.normalize();
  I.q[0] = I.q_pred[0] = q.w();
  I.q[1] = I.q_pred[1] = q.x();
  I.q[2] = I.q_pred[2] = q.y();
  I.q[3] = I.q_pred[3] = q.z();
  for (int k = 0; k < I.J; ++k) {
    const hand::DofSpec& d = I.model.dofs()[size_t(k)];
    I.angles[size_t(k)] = std::clamp(s.angles[size_t(k)], d.lower, d.upper);
  }
  I.angles_pred = I.angles;
  if (I.S > 0) {
    I.heading[0] = I.heading_prev[0] = s.shared_heading;
    for (int h = 0; h < I.S; ++h)
      I.heading[size_t(1 + h)] = I.heading_prev[size_t(1 + h)] =
          h < int(s.headings.size()) ? s.headings[size_t(h)] : 0.0;
  }
  I.have_prev = I.have_prev2 = false;
  I.first = true;
}

FrameReport FrameSolver::solve(const double* p_W, const uint8_t* visible, const double* q_WS) {
  Impl& I = *impl_;
  FrameReport rep;
  for (int m = 0; m < I.M; ++m) {
    I.obs_vis[size_t(m)] = visible[m] ? 1 : 0;
    rep.visible += I.obs_vis[size_t(m)];
    for (int c = 0; c < 3; ++c) I.obs_p[size_t(3 * m + c)] = visible[m] ? p_W[3 * m + c] : 0.0;
  }
  for (int s = 0; s < I.S; ++s) {
    for (int c = 0; c < 4; ++c) I.obs_q[size_t(4 * s + c)] = q_WS[4 * s + c];
    I.sensor_costs[size_t(s)]->refresh();
  }
  I.predict();
  // The first frame of a track: priors from a guess, so they are weak, and more iterations.
  const bool first = I.first;
  if (first) {
    for (double& w : I.w_t) w *= 1e-3;
    I.w_q *= 1e-3;
    for (double& w : I.w_heading) w = 1.0 / kLooseHeadingSigma;
    I.solver.max_num_iterations = std::max(I.options.max_iterations, kFirstFrameIterations);
  }
  ceres::Solve(I.solver, I.problem.get(), &I.summary);
  if (first) {
    for (double& w : I.w_t) w *= 1e3;
    I.w_q *= 1e3;
    I.w_heading.assign(I.w_heading.size(), I.w_head_normal);
    I.w_heading[0] = I.w_shared_normal;
    I.solver.max_num_iterations = I.options.max_iterations;
    I.first = false;
  }
  rep.iterations = int(I.summary.iterations.size());
  rep.usable = I.summary.IsSolutionUsable();
  // Keep the quaternion canonical and normalized for the history.
  const double n = std::sqrt(I.q[0] * I.q[0] + I.q[1] * I.q[1] + I.q[2] * I.q[2] + I.q[3] * I.q[3]);
  for (double& v : I.q) v /= n;
  I.push_history();

  // Residual report with plain double kinematics.
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Quaterniond(I.q[0], I.q[1], I.q[2], I.q[3]).toRotationMatrix();
  X.translation() = Eigen::Vector3d(I.t[0], I.t[1], I.t[2]);
  geometry_fk(I.model, I.geometry, X, I.angles.data(), nullptr, &I.p_WM, I.S > 0 ? &I.R_WS : nullptr);
  double se = 0;
  for (int m = 0; m < I.M; ++m) {
    if (!I.obs_vis[size_t(m)]) continue;
    se += (I.p_WM.col(m) - Eigen::Vector3d(p_W[3 * m], p_W[3 * m + 1], p_W[3 * m + 2])).squaredNorm();
  }
  rep.marker_rms_m = rep.visible > 0 ? std::sqrt(se / rep.visible) : 0.0;
  double sg = 0;
  for (int s = 0; s < I.S; ++s) {
    const Eigen::Quaterniond h(
        Eigen::AngleAxisd(I.heading[0] + I.heading[size_t(1 + s)], Eigen::Vector3d::Unit(I.options.up_axis)));
    const double a = core::rotation_angle_between(h * I.R_WS[size_t(s)], core::quat_from_wxyz(q_WS + 4 * s));
    sg += a * a;
  }
  rep.glove_rms_rad = I.S > 0 ? std::sqrt(sg / I.S) : 0.0;
  return rep;
}

TrackState FrameSolver::state() const {
  const Impl& I = *impl_;
  TrackState s;
  s.X_WH.linear() = Eigen::Quaterniond(I.q[0], I.q[1], I.q[2], I.q[3]).normalized().toRotationMatrix();
  s.X_WH.translation() = Eigen::Vector3d(I.t[0], I.t[1], I.t[2]);
  s.angles = I.angles;
  if (I.S > 0) {
    s.shared_heading = I.heading[0];
    s.headings.assign(I.heading.begin() + 1, I.heading.end());
  }
  return s;
}

void FrameSolver::state_to_arrays(float* angles, float* X_WH7) const {
  const Impl& I = *impl_;
  for (int k = 0; k < I.J; ++k) angles[k] = float(I.angles[size_t(k)]);
  for (int c = 0; c < 3; ++c) X_WH7[c] = float(I.t[c]);
  const double sign = I.q[0] < 0 ? -1.0 : 1.0;
  for (int c = 0; c < 4; ++c) X_WH7[3 + c] = float(sign * I.q[c]);
}

}  // namespace fingertrack::fusion
