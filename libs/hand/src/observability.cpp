// layout_observability: per-DoF sensitivity of the markers over a pose sample, and the one
// added marker that helps most (see observability.h).
#include "fingertrack/hand/observability.h"

#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <numeric>
#include <random>

#include "fingertrack/core/error.h"
#include "fingertrack/core/rotation.h"
#include "fingertrack/core/units.h"
#include "fingertrack/hand/model_view.h"

namespace fingertrack::hand {
namespace {

// Sensitivities and singular values below this (metres per radian, 1.7e-5 mm/deg) are
// numerically zero: exact dependencies come out near 1e-17 with analytic columns.
constexpr double kZero = 1e-6;
// A partner DoF "explains" a column when its share of the projection is at least this.
constexpr double kPartnerShare = 0.3;
// Candidates this close to a marker of the layout (at rest) are that marker.
constexpr double kSameMarker = 0.005;

struct Point {
  int bone = -1;
  Eigen::Vector3d p_B = Eigen::Vector3d::Zero();
};

// DoFs that move a point riding on `bone`: those of the bone and of its ancestors.
std::vector<int> moving_dofs(const HandModel& m, int bone) {
  std::vector<int> out;
  for (int b = bone; b >= 0; b = m.bones()[size_t(b)].parent) {
    const BoneSpec& bs = m.bones()[size_t(b)];
    for (int k = 0; k < bs.num_dofs; ++k) out.push_back(bs.first_dof + k);
  }
  std::sort(out.begin(), out.end());
  return out;
}

// World axis and centre of every DoF at a pose (X_WB from forward kinematics).
struct DofAxes {
  std::vector<Eigen::Vector3d> axis, centre;
};

void dof_axes(const HandModel& m, const HandData& d, const double* q, DofAxes* out) {
  out->axis.resize(size_t(m.num_dofs()));
  out->centre.resize(size_t(m.num_dofs()));
  for (int b = 0; b < m.num_bones(); ++b) {
    const BoneSpec& bs = m.bones()[size_t(b)];
    // R_WB = R_partial(k) * R_ak(q_k) * ...: peel the rotations off from the last DoF; the
    // axis of DoF k is column a_k of the rotation before it is applied.
    Eigen::Matrix3d R = d.X_WB[size_t(b)].linear();
    for (int k = bs.num_dofs - 1; k >= 0; --k) {
      const int j = bs.first_dof + k;
      const int a = m.dofs()[size_t(j)].axis;
      out->axis[size_t(j)] = R.col(a);
      out->centre[size_t(j)] = d.X_WB[size_t(b)].translation();
      R = R * core::axis_rotation(a, q[j]).transpose();
    }
  }
}

// Rows of one point: dp/dq_j = axis_j x (p - centre_j) for the DoFs that move it.
void point_rows(const HandData& d, const DofAxes& ax, const Point& pt, const std::vector<int>& moving,
                Eigen::Ref<Eigen::MatrixXd> rows) {
  rows.setZero();
  const Eigen::Vector3d p = d.X_WB[size_t(pt.bone)] * pt.p_B;
  for (int j : moving) rows.col(j) = ax.axis[size_t(j)].cross(p - ax.centre[size_t(j)]);
}

double quantile(std::vector<double> v, double f) {
  if (v.empty()) return 0.0;
  const size_t k = std::min(v.size() - 1, size_t(f * double(v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + long(k), v.end());
  return v[k];
}

int median_int(std::vector<int> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// Per column of A: the norm of its residual after projecting onto the other columns, and the
// columns that carry at least kPartnerShare of that projection (min-norm coefficients).
void column_sensitivities(const Eigen::MatrixXd& A, std::vector<double>* sens, std::vector<std::vector<int>>* partners) {
  const int n = int(A.cols());
  sens->assign(size_t(n), 0.0);
  if (partners) partners->assign(size_t(n), {});
  if (A.rows() == 0) return;
  for (int j = 0; j < n; ++j) {
    const double norm_j = A.col(j).norm();
    if (norm_j < kZero) continue;
    if (n == 1) {
      (*sens)[size_t(j)] = norm_j;
      continue;
    }
    Eigen::MatrixXd O(A.rows(), n - 1);
    for (int k = 0, c = 0; k < n; ++k)
      if (k != j) O.col(c++) = A.col(k);
    Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(O);
    cod.setThreshold(1e-10);
    const Eigen::VectorXd coef = cod.solve(A.col(j));
    (*sens)[size_t(j)] = (A.col(j) - O * coef).norm();
    if (!partners) continue;
    for (int k = 0, c = 0; k < n; ++k) {
      if (k == j) continue;
      if (std::abs(coef[c]) * A.col(k).norm() >= kPartnerShare * norm_j) (*partners)[size_t(j)].push_back(k);
      ++c;
    }
  }
}

int block_rank(const Eigen::MatrixXd& A, double* min_singular) {
  if (A.rows() == 0 || A.cols() == 0) {
    *min_singular = 0.0;
    return 0;
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A);
  const Eigen::VectorXd s = svd.singularValues();
  int r = 0;
  for (int i = 0; i < int(s.size()); ++i) r += s[i] > kZero;
  *min_singular = s.size() < A.cols() ? 0.0 : s[s.size() - 1];
  return r;
}

// Union-find over DoFs: DoFs moved together by some marker share rows.
int find(std::vector<int>& parent, int x) {
  while (parent[size_t(x)] != x) x = parent[size_t(x)] = parent[size_t(parent[size_t(x)])];
  return x;
}

std::string grade_of(const ObservabilityOptions& o, double unobserved_fraction, double precision_deg) {
  if (unobserved_fraction >= 0.5) return "unobserved";
  if (precision_deg <= o.good_deg) return "good";
  if (precision_deg <= o.poor_deg) return "weak";
  return "poor";
}

int grade_rank(const std::string& g) {
  return g == "good" ? 3 : g == "weak" ? 2 : g == "poor" ? 1 : 0;
}

// Per-DoF figures from the samples of one DoF.
DofObservability summarize(const HandModel& m, const ObservabilityOptions& o, int j, const std::vector<double>& s,
                           const std::map<int, int>& partner_counts) {
  DofObservability d;
  d.name = m.dofs()[size_t(j)].name;
  d.median_m_per_rad = quantile(s, 0.5);
  d.p10_m_per_rad = quantile(s, 0.1);
  int zero = 0;
  for (double v : s) zero += v < kZero;
  d.unobserved_fraction = s.empty() ? 1.0 : double(zero) / double(s.size());
  d.precision_deg = d.median_m_per_rad < kZero ? std::numeric_limits<double>::infinity()
                                               : o.marker_noise_m / d.median_m_per_rad * core::kDegPerRad;
  d.grade = grade_of(o, d.unobserved_fraction, d.precision_deg);
  if (d.grade != "good") {
    std::vector<std::pair<int, int>> p;
    for (const auto& [k, n] : partner_counts)
      if (2 * n >= int(s.size())) p.push_back({n, k});
    std::sort(p.begin(), p.end(), [](const auto& a, const auto& b) { return a.first != b.first ? a.first > b.first : a.second < b.second; });
    for (const auto& [n, k] : p) d.confused_with.push_back(m.dofs()[size_t(k)].name);
  }
  return d;
}

double dof_score(const ObservabilityOptions& o, double median_m_per_rad) {
  const double good = o.marker_noise_m / (o.good_deg * core::kRadPerDeg);
  return std::min(1.0, median_m_per_rad / good);
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

double point_segment_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d d = b - a;
  const double l2 = d.squaredNorm();
  const double s = l2 > 0 ? std::clamp((p - a).dot(d) / l2, 0.0, 1.0) : 0.0;
  return (p - (a + s * d)).norm();
}

}  // namespace

void ObservabilityOptions::validate() const {
  const char* w = "observability options";
  FT_CHECK_INPUT(num_poses >= 1 && num_poses <= 100000, w, "num_poses = ", num_poses, ": must be in [1, 100000]");
  FT_CHECK_INPUT(std::isfinite(marker_noise_m) && marker_noise_m > 0 && marker_noise_m <= 0.1, w,
                 "marker_noise_m = ", marker_noise_m, ": must be in (0, 0.1] metres");
  FT_CHECK_INPUT(std::isfinite(good_deg) && std::isfinite(poor_deg) && good_deg > 0 && good_deg <= poor_deg, w,
                 "good_deg = ", good_deg, ", poor_deg = ", poor_deg, ": need 0 < good_deg <= poor_deg");
  FT_CHECK_INPUT(candidates >= 0 && candidates <= 1000, w, "candidates = ", candidates, ": must be in [0, 1000]");
}

Eigen::MatrixXd point_jacobian_H(const HandModel& m, const double* q, const std::vector<int>& bones,
                                 const std::vector<Eigen::Vector3d>& p_B) {
  FT_ASSERT(bones.size() == p_B.size(), "point_jacobian_H: bones and points differ in number");
  HandData d = m.make_data();
  m.forward_kinematics(Eigen::Isometry3d::Identity(), q, &d);
  DofAxes ax;
  dof_axes(m, d, q, &ax);
  Eigen::MatrixXd J(3 * Eigen::Index(bones.size()), m.num_dofs());
  for (size_t i = 0; i < bones.size(); ++i)
    point_rows(d, ax, {bones[i], p_B[i]}, moving_dofs(m, bones[i]), J.middleRows(3 * Eigen::Index(i), 3));
  return J;
}

namespace {

// DoFs that share markers form a group (their columns are orthogonal to all others): fills
// `groups` (each with its DoFs) and returns each DoF's group and each group's markers.
struct DofGrouping {
  std::vector<int> group;                     // per DoF
  std::vector<std::vector<int>> group_points;  // per group: the markers that move with it
};
DofGrouping group_dofs(int D, const std::vector<std::vector<int>>& moving,
                       std::vector<DofGroupRank>* groups) {
  const int M = int(moving.size());
  std::vector<int> uf(static_cast<size_t>(D));
  std::iota(uf.begin(), uf.end(), 0);
  for (const auto& mv : moving)
    for (size_t k = 1; k < mv.size(); ++k) uf[size_t(find(uf, mv[k]))] = find(uf, mv[0]);
  std::map<int, int> group_of_root;
  DofGrouping out;
  out.group.assign(size_t(D), 0);
  for (int j = 0; j < D; ++j) {
    const int r = find(uf, j);
    if (!group_of_root.count(r)) {
      group_of_root[r] = int(groups->size());
      groups->emplace_back();
    }
    out.group[size_t(j)] = group_of_root[r];
    (*groups)[size_t(out.group[size_t(j)])].dofs.push_back(j);
  }
  out.group_points.assign(groups->size(), {});
  for (int i = 0; i < M; ++i)
    if (!moving[size_t(i)].empty()) out.group_points[size_t(out.group[size_t(moving[size_t(i)][0])])].push_back(i);
  return out;
}

// The layout's median distance of a finger marker from its bone's segment (the candidates'
// standoff); 1 cm without finger markers.
double median_standoff_m(const HandModel& m, const HandData& rest,
                         const std::vector<std::vector<int>>& children) {
  std::vector<double> standoffs;
  for (const MarkerSpec& mk : m.markers()) {
    if (mk.bone <= 0) continue;
    const Eigen::Vector3d p = rest.X_WB[size_t(mk.bone)] * mk.p_BM;
    double best = std::numeric_limits<double>::infinity();
    const int par = m.bones()[size_t(mk.bone)].parent;
    if (par >= 0) best = point_segment_distance(p, rest.X_WB[size_t(par)].translation(),
                                                 rest.X_WB[size_t(mk.bone)].translation());
    for (int c : children[size_t(mk.bone)])
      best = std::min(best, point_segment_distance(p, rest.X_WB[size_t(mk.bone)].translation(),
                                                   rest.X_WB[size_t(c)].translation()));
    standoffs.push_back(best);
  }
  return standoffs.empty() ? 0.010 : quantile(standoffs, 0.5);
}

struct Candidate {
  MarkerCandidate info;
  Point pt;
  std::vector<int> moving;
  std::vector<int> dofs;     // DoFs whose figures it changes (the merged groups)
  std::vector<int> groups;
  std::vector<std::vector<double>> sens;  // per entry of dofs: samples
};

// One more marker at the midpoint and at the distal end of every moving segment, on its
// dorsal side, where no marker of the layout already is.
std::vector<Candidate> candidate_markers(const HandModel& m, const HandData& rest,
                                         const std::vector<std::vector<int>>& children,
                                         const std::vector<int>& group,
                                         const ObservabilitySummary& out) {
  const int M = m.num_markers();
  std::vector<Candidate> cands;
  const Eigen::Vector3d back_H = back_of_hand_H(m);
  const Eigen::Matrix3Xd rest_markers = rest.p_WM;
  {
    for (int b = 1; b < m.num_bones(); ++b) {
      const BoneSpec& bs = m.bones()[size_t(b)];
      if (bs.num_dofs == 0) continue;
      for (int c : children[size_t(b)]) {
        const Eigen::Vector3d seg = m.bones()[size_t(c)].offset_P;
        if (seg.norm() < 1e-6) continue;
        const Eigen::Vector3d dir = seg.normalized();
        // Dorsal: against the motion of the segment under the widest-range DoF.
        int widest = bs.first_dof;
        for (int k = 1; k < bs.num_dofs; ++k) {
          const DofSpec& dk = m.dofs()[size_t(bs.first_dof + k)];
          const DofSpec& dw = m.dofs()[size_t(widest)];
          if (dk.upper - dk.lower > dw.upper - dw.lower) widest = bs.first_dof + k;
        }
        Eigen::Vector3d dorsal = -Eigen::Vector3d::Unit(m.dofs()[size_t(widest)].axis).cross(dir);
        if (dorsal.norm() < 0.1) {  // a twist-like widest DoF: the back of the hand instead
          dorsal = rest.X_WB[size_t(b)].linear().transpose() * back_H;
          dorsal -= dorsal.dot(dir) * dir;
          if (dorsal.norm() < 0.1) continue;
        }
        dorsal.normalize();
        const double standoff = std::max(out.standoff_m, m.bones()[size_t(c)].radius + 0.002);
        for (int where = 0; where < 2; ++where) {
          Candidate cd;
          cd.pt.bone = b;
          cd.pt.p_B = (where == 0 ? 0.5 : 1.0) * seg + standoff * dorsal;
          cd.info.bone = b;
          cd.info.p_BM = cd.pt.p_B;
          cd.info.p_H_rest = rest.X_WB[size_t(b)] * cd.pt.p_B;
          bool taken = false;
          for (int i = 0; i < M; ++i) taken = taken || (rest_markers.col(i) - cd.info.p_H_rest).norm() < kSameMarker;
          if (taken) continue;
          cd.info.label = bs.name + (where == 0 ? " midpoint" : " distal end") + " (segment " + bs.name + " -> " +
                          m.bones()[size_t(c)].name + ")";
          cd.moving = moving_dofs(m, b);
          for (int j : cd.moving)
            if (std::find(cd.groups.begin(), cd.groups.end(), group[size_t(j)]) == cd.groups.end())
              cd.groups.push_back(group[size_t(j)]);
          for (int g : cd.groups)
            for (int j : out.groups[size_t(g)].dofs) cd.dofs.push_back(j);
          std::sort(cd.dofs.begin(), cd.dofs.end());
          cd.sens.assign(cd.dofs.size(), {});
          cands.push_back(std::move(cd));
        }
      }
    }
  }
  return cands;
}

// Each candidate's score gain over the layout; the best o.candidates into out->best.
void rank_candidates(const HandModel& m, const ObservabilityOptions& o, std::vector<Candidate>* candidates,
                     ObservabilitySummary* out_) {
  ObservabilitySummary& out = *out_;
  std::vector<Candidate>& cands = *candidates;
  for (Candidate& cd : cands) {
    double before = 0.0, after = 0.0;
    for (size_t k = 0; k < cd.dofs.size(); ++k) {
      const int j = cd.dofs[k];
      const DofObservability now = summarize(m, o, j, cd.sens[k], {});
      before += dof_score(o, out.dofs[size_t(j)].median_m_per_rad);
      after += dof_score(o, now.median_m_per_rad);
      if (grade_rank(now.grade) > grade_rank(out.dofs[size_t(j)].grade) ||
          (now.grade != "good" && now.median_m_per_rad > 1.5 * out.dofs[size_t(j)].median_m_per_rad + kZero))
        cd.info.changed.push_back(now);
    }
    cd.info.score_gain = after - before;
  }
  std::stable_sort(cands.begin(), cands.end(),
                   [](const Candidate& a, const Candidate& b) { return a.info.score_gain > b.info.score_gain + 1e-12; });
  for (const Candidate& cd : cands) {
    if (int(out.best.size()) >= o.candidates || cd.info.score_gain <= 1e-6) break;
    out.best.push_back(cd.info);
  }
}

}  // namespace

ObservabilitySummary layout_observability(const HandModel& m, const ObservabilityOptions& o) {
  o.validate();
  ObservabilitySummary out;
  out.options = o;
  const int D = m.num_dofs();
  out.num_dofs = D;

  // Points of the layout and the DoFs that move each.
  std::vector<Point> pts;
  std::vector<std::vector<int>> moving;
  for (const MarkerSpec& mk : m.markers()) {
    pts.push_back({mk.bone, mk.p_BM});
    moving.push_back(moving_dofs(m, mk.bone));
  }
  const DofGrouping grouping = group_dofs(D, moving, &out.groups);
  const std::vector<int>& group = grouping.group;
  const std::vector<std::vector<int>>& group_points = grouping.group_points;
  const int G = int(out.groups.size());

  // Candidate places for one more marker.
  HandData rest = m.make_data();
  const std::vector<double> zero(size_t(D), 0.0);
  m.forward_kinematics(Eigen::Isometry3d::Identity(), zero.data(), &rest);
  std::vector<std::vector<int>> children(static_cast<size_t>(m.num_bones()));
  for (int b = 1; b < m.num_bones(); ++b) children[size_t(m.bones()[size_t(b)].parent)].push_back(b);
  out.standoff_m = median_standoff_m(m, rest, children);
  std::vector<Candidate> cands;
  if (o.candidates > 0) cands = candidate_markers(m, rest, children, group, out);
  out.num_candidates = int(cands.size());

  // The pose sample.
  std::mt19937_64 rng(o.seed);
  auto uniform = [&rng] { return double(rng() >> 11) * 0x1.0p-53; };
  std::vector<std::vector<double>> sens(static_cast<size_t>(D));
  std::vector<std::map<int, int>> partner_counts(static_cast<size_t>(D));
  std::vector<std::vector<int>> group_ranks(static_cast<size_t>(G));
  std::vector<int> ranks;
  std::vector<double> min_singular;
  std::vector<double> q(static_cast<size_t>(D));
  HandData d = m.make_data();
  DofAxes ax;
  auto block_of = [&](const std::vector<int>& dofs, const std::vector<int>& points, const Candidate* extra) {
    const int rows = 3 * int(points.size()) + (extra ? 3 : 0);
    Eigen::MatrixXd full(rows, D), A(rows, Eigen::Index(dofs.size()));
    for (size_t i = 0; i < points.size(); ++i)
      point_rows(d, ax, pts[size_t(points[i])], moving[size_t(points[i])], full.middleRows(3 * Eigen::Index(i), 3));
    if (extra) point_rows(d, ax, extra->pt, extra->moving, full.bottomRows(3));
    for (size_t k = 0; k < dofs.size(); ++k) A.col(Eigen::Index(k)) = full.col(dofs[k]);
    return A;
  };
  for (int pose = 0; pose < o.num_poses; ++pose) {
    for (int j = 0; j < D; ++j) {
      const DofSpec& s = m.dofs()[size_t(j)];
      q[size_t(j)] = s.lower + uniform() * (s.upper - s.lower);
    }
    m.forward_kinematics(Eigen::Isometry3d::Identity(), q.data(), &d);
    dof_axes(m, d, q.data(), &ax);
    int rank = 0;
    double smin = std::numeric_limits<double>::infinity();
    for (int g = 0; g < G; ++g) {
      const std::vector<int>& dofs = out.groups[size_t(g)].dofs;
      const Eigen::MatrixXd A = block_of(dofs, group_points[size_t(g)], nullptr);
      std::vector<double> s;
      std::vector<std::vector<int>> partners;
      column_sensitivities(A, &s, &partners);
      for (size_t k = 0; k < dofs.size(); ++k) {
        sens[size_t(dofs[k])].push_back(s[k]);
        for (int p : partners[k]) ++partner_counts[size_t(dofs[k])][dofs[size_t(p)]];
      }
      double gmin = 0.0;
      const int r = block_rank(A, &gmin);
      group_ranks[size_t(g)].push_back(r);
      rank += r;
      smin = std::min(smin, gmin);
    }
    ranks.push_back(rank);
    min_singular.push_back(D == 0 ? 0.0 : smin);
    for (Candidate& cd : cands) {
      std::vector<int> points;
      for (int g : cd.groups) points.insert(points.end(), group_points[size_t(g)].begin(), group_points[size_t(g)].end());
      const Eigen::MatrixXd A = block_of(cd.dofs, points, &cd);
      std::vector<double> s;
      column_sensitivities(A, &s, nullptr);
      for (size_t k = 0; k < cd.dofs.size(); ++k) cd.sens[k].push_back(s[k]);
    }
  }

  for (int j = 0; j < D; ++j) {
    out.dofs.push_back(summarize(m, o, j, sens[size_t(j)], partner_counts[size_t(j)]));
    out.score += dof_score(o, out.dofs.back().median_m_per_rad);
  }
  for (int g = 0; g < G; ++g) {
    DofGroupRank& gr = out.groups[size_t(g)];
    gr.median_rank = median_int(group_ranks[size_t(g)]);
    gr.min_rank = *std::min_element(group_ranks[size_t(g)].begin(), group_ranks[size_t(g)].end());
    gr.max_rank = *std::max_element(group_ranks[size_t(g)].begin(), group_ranks[size_t(g)].end());
  }
  if (!ranks.empty()) {
    out.median_rank = median_int(ranks);
    out.min_rank = *std::min_element(ranks.begin(), ranks.end());
    out.max_rank = *std::max_element(ranks.begin(), ranks.end());
    out.median_min_singular_m_per_rad = quantile(min_singular, 0.5);
  }

  rank_candidates(m, o, &cands, &out);
  return out;
}

std::string ObservabilitySummary::to_text(const HandModel& m) const {
  const ObservabilityOptions& o = options;
  auto mmdeg = [](double m_per_rad) { return m_per_rad * 1e3 * core::kRadPerDeg; };
  auto precision = [](double deg) { return std::isfinite(deg) ? fmt("%.1f deg", deg) : std::string("-"); };
  std::string t;
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "observability (%d poses drawn within the limits, seed %llu): sensitivity = marker motion no other "
                "DoF explains, mm/deg (median, 10th percentile); precision = angle std for %.1f mm marker noise\n",
                o.num_poses, static_cast<unsigned long long>(o.seed), o.marker_noise_m * 1e3);
  t += buf;
  if (dofs.empty()) return t + "  no DoFs\n";
  t += "  DoF          sensitivity  precision  grade\n";
  for (const DofObservability& d : dofs) {
    std::snprintf(buf, sizeof buf, "  %-12s %5.3f %5.3f  %9s  %s", d.name.c_str(), mmdeg(d.median_m_per_rad),
                  mmdeg(d.p10_m_per_rad), precision(d.precision_deg).c_str(), d.grade.c_str());
    std::string line = buf;
    if (d.unobserved_fraction > 0)
      line += fmt(" (zero in %.0f %% of poses)", 100.0 * d.unobserved_fraction);
    if (!d.confused_with.empty()) {
      line += ", confused with ";
      for (size_t k = 0; k < d.confused_with.size(); ++k) line += (k ? ", " : "") + d.confused_with[k];
    }
    t += line + "\n";
  }
  std::string deficient;
  for (const DofGroupRank& g : groups) {
    if (g.median_rank >= int(g.dofs.size())) continue;
    std::string names;
    for (size_t k = 0; k < g.dofs.size(); ++k) names += (k ? ", " : "") + m.dofs()[size_t(g.dofs[k])].name;
    deficient += "    " + std::to_string(int(g.dofs.size()) - g.median_rank) + " of " + std::to_string(g.dofs.size()) +
                 " combinations unobserved among " + names + "\n";
  }
  std::snprintf(buf, sizeof buf,
                "  rank of the marker Jacobian: %d of %d (median over poses; %d..%d), smallest singular value %.3f "
                "mm/deg (median)\n",
                median_rank, num_dofs, min_rank, max_rank, mmdeg(median_min_singular_m_per_rad));
  t += buf;
  if (!deficient.empty()) t += "  rank deficient (the motion prior or another sensor has to decide these):\n" + deficient;
  int good = 0;
  for (const DofObservability& d : dofs) good += d.grade == "good";
  std::snprintf(buf, sizeof buf, "  score %.1f of %d (a DoF counts 1 when good, %.1f deg or better); %d good\n", score,
                num_dofs, o.good_deg, good);
  t += buf;
  if (o.candidates == 0) return t;
  std::snprintf(buf, sizeof buf,
                "best added marker (of %d places: each segment's midpoint and distal end, dorsal, %.1f mm out or 2 mm "
                "outside its capsule):\n",
                num_candidates, standoff_m * 1e3);
  t += buf;
  if (best.empty()) return t + "  none raises the score\n";
  for (size_t i = 0; i < best.size(); ++i) {
    const MarkerCandidate& c = best[i];
    std::snprintf(buf, sizeof buf, "  %zu. %s, bone frame [%.1f, %.1f, %.1f] mm, rest in H [%.1f, %.1f, %.1f] mm: score +%.2f",
                  i + 1, c.label.c_str(), c.p_BM.x() * 1e3, c.p_BM.y() * 1e3, c.p_BM.z() * 1e3, c.p_H_rest.x() * 1e3,
                  c.p_H_rest.y() * 1e3, c.p_H_rest.z() * 1e3, c.score_gain);
    std::string line = buf;
    for (size_t k = 0; k < c.changed.size(); ++k) {
      const DofObservability& n = c.changed[k];
      const int j = m.dof_index(n.name);
      line += (k ? ", " : "; ") + n.name + " " + dofs[size_t(j)].grade + " -> " + n.grade + " (" +
              precision(n.precision_deg) + ")";
    }
    t += line + "\n";
  }
  return t;
}

}  // namespace fingertrack::hand
