#include "chain_solver.h"

#include <ceres/tiny_solver.h>
#include <ceres/tiny_solver_autodiff_function.h>

#include <cmath>

#include "fingertrack/core/error.h"
#include "fingertrack/hand/kinematics.h"

namespace fingertrack::sim::detail {
namespace {

template <typename T>
void positions(const hand::HandModel& m, const Chain& c, const T* q, hand::Vec3T<T>* p) {
  hand::Mat3T<T> R;
  hand::Vec3T<T> o;
  for (int r = 0; r < 3; ++r) {
    o(r) = T(c.X_H_base.translation()(r));
    for (int k = 0; k < 3; ++k) R(r, k) = T(c.X_H_base.linear()(r, k));
  }
  chain_positions(m, c.bones.data(), int(c.bones.size()), R, o, q, p);
}

// Residuals: model segment direction minus source segment direction, then regularization.
struct DirectionResiduals {
  const hand::HandModel& m;
  const Chain& c;
  const std::vector<Eigen::Vector3d>& target;

  int NumResiduals() const { return int(3 * c.segments.size() + c.dofs.size()); }

  template <typename T>
  bool operator()(const T* q, T* r) const {
    using std::sqrt;
    hand::kin_detail::StackArray<hand::Vec3T<T>, hand::kMaxKinematicBones> p(int(c.bones.size()));
    positions(m, c, q, p.data());
    const size_t S = c.segments.size();
    for (size_t s = 0; s < S; ++s) {
      const auto [a, b] = c.segments[s];
      const hand::Vec3T<T> d = p.data()[b] - p.data()[a];
      const T len = sqrt(d(0) * d(0) + d(1) * d(1) + d(2) * d(2));
      for (int k = 0; k < 3; ++k) r[3 * s + size_t(k)] = d(k) / len - target[s](k);
    }
    for (size_t i = 0; i < c.dofs.size(); ++i) r[3 * S + i] = kChainRegularization * q[i];
    return true;
  }
};

template <int N>
void solve_fixed(const DirectionResiduals& f, double* q) {
  using Function = ceres::TinySolverAutoDiffFunction<DirectionResiduals, Eigen::Dynamic, N>;
  const Function function(f);
  ceres::TinySolver<Function> solver;
  // Converge to the minimum, not to a cost level: the regularization leaves curvatures of
  // ~1e-6 on the DoFs the geometry hardly decides, where the default gradient (1e-10) and
  // absolute cost change (1e-6) tests stop up to 2e-5 rad short (test_chain_solver).
  solver.options.gradient_tolerance = 1e-16;
  solver.options.function_tolerance = 1e-20;
  solver.options.parameter_tolerance = 1e-10;
  solver.options.cost_threshold = 0.0;
  Eigen::Map<Eigen::Matrix<double, N, 1>> q_chain(q);
  Eigen::Matrix<double, N, 1> x = q_chain;
  solver.Solve(function, &x);
  q_chain = x;
}

template <int N>
void solve_sized(int n, const DirectionResiduals& f, double* q) {
  if constexpr (N <= kMaxChainDofs) {
    if (n == N) return solve_fixed<N>(f, q);
    solve_sized<N + 1>(n, f, q);
  }
}

}  // namespace

void chain_positions(const hand::HandModel& m, const Chain& c, const double* q, std::vector<Eigen::Vector3d>* p) {
  p->resize(c.bones.size());
  positions(m, c, q, p->data());
}

void solve_chain(const hand::HandModel& m, const Chain& c, const std::vector<Eigen::Vector3d>& target, double* q) {
  const int n = int(c.dofs.size());
  FT_ASSERT(n <= kMaxChainDofs, "solve_chain: ", n, " chain DoFs, at most ", kMaxChainDofs);
  FT_ASSERT(target.size() == c.segments.size(), "solve_chain: one target per segment");
  if (n > 0) solve_sized<1>(n, DirectionResiduals{m, c, target}, q);
}

}  // namespace fingertrack::sim::detail
