#include "fingertrack/sim/gestures.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <map>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/units.h"
#include "fingertrack/sim/motion.h"
#include "fingertrack/core/toml_reader.h"

namespace fingertrack::sim {
namespace {


bool match_class(const std::string& p, size_t* i, char c) {
  // p[*i] == '['; on return *i is past the closing ']'.
  size_t j = *i + 1;
  bool negate = j < p.size() && (p[j] == '!' || p[j] == '^');
  if (negate) ++j;
  bool hit = false;
  for (; j < p.size() && p[j] != ']'; ++j) {
    if (j + 2 < p.size() && p[j + 1] == '-' && p[j + 2] != ']') {
      if (c >= p[j] && c <= p[j + 2]) hit = true;
      j += 2;
    } else if (p[j] == c) {
      hit = true;
    }
  }
  *i = j + 1;
  return hit != negate;
}

bool glob_at(const std::string& p, size_t i, const std::string& s, size_t k) {
  while (i < p.size()) {
    if (p[i] == '*') {
      while (i < p.size() && p[i] == '*') ++i;
      if (i == p.size()) return true;
      for (size_t m = k; m <= s.size(); ++m)
        if (glob_at(p, i, s, m)) return true;
      return false;
    }
    if (k >= s.size()) return false;
    if (p[i] == '?') {
      ++i;
    } else if (p[i] == '[') {
      if (!match_class(p, &i, s[k])) return false;
    } else {
      if (p[i] != s[k]) return false;
      ++i;
    }
    ++k;
  }
  return k == s.size();
}

// Phase of each DoF for oscillations: fingers in their order across the palm.
std::vector<double> finger_order_phase(const hand::HandModel& model, const MotionOptions& motion,
                                       double step) {
  const DofRoles roles = dof_roles(model, motion);
  std::vector<double> phase(size_t(model.num_dofs()), 0.0);
  for (int d = 0; d < model.num_dofs(); ++d)
    if (roles.finger[size_t(d)] >= 0) phase[size_t(d)] = step * roles.finger[size_t(d)];
  return phase;
}

std::vector<int> chain_dofs(const hand::HandModel& model, int bone) {
  std::vector<int> out;
  for (int b = bone; b >= 0; b = model.bones()[size_t(b)].parent) {
    const hand::BoneSpec& s = model.bones()[size_t(b)];
    for (int k = 0; k < s.num_dofs; ++k) out.push_back(s.first_dof + k);
  }
  return out;
}

}  // namespace

bool glob_match(const std::string& pattern, const std::string& name) {
  return glob_at(pattern, 0, name, 0);
}

void JointLimits::clamp(double* q) const {
  for (size_t d = 0; d < lower.size(); ++d) q[d] = std::clamp(q[d], lower[d], upper[d]);
}

JointLimits motion_limits(const hand::HandModel& model, const MotionOptions& motion) {
  JointLimits l;
  const Eigen::VectorXd lo = model.lower_limits(), hi = model.upper_limits();
  l.lower.assign(lo.data(), lo.data() + lo.size());
  l.upper.assign(hi.data(), hi.data() + hi.size());
  for (const MotionOptions::LimitOverride& o : motion.limits_deg) {
    int hits = 0;
    for (int d = 0; d < model.num_dofs(); ++d) {
      if (!glob_match(o.pattern, model.dofs()[size_t(d)].name)) continue;
      l.lower[size_t(d)] = o.lo_deg * core::kRadPerDeg;
      l.upper[size_t(d)] = o.hi_deg * core::kRadPerDeg;
      ++hits;
    }
    if (hits == 0)
      throw core::InputError("motion.limits_deg", "pattern '" + o.pattern + "' matches no DoF of hand model '" +
                                                model.name() + "'");
  }
  return l;
}

void Gesture::draw(Rng& rng, std::vector<double>* target) const {
  *target = angles;
  if (!closure_dofs.empty()) {
    const double f = closure.hi > closure.lo ? rng.uniform(closure.lo, closure.hi) : closure.lo;
    for (int d : closure_dofs) (*target)[size_t(d)] *= f;
  }
  for (size_t d = 0; d < half_range.size(); ++d)
    if (half_range[d] > 0.0) (*target)[d] += rng.uniform(-half_range[d], half_range[d]);
}

const Gesture* GestureLibrary::find(const std::string& name) const {
  for (const Gesture& g : gestures)
    if (g.name == name) return &g;
  return nullptr;
}

ContactPoint finger_pad(const hand::HandModel& model, const MotionOptions& motion, int bone) {
  ContactPoint c{bone, Eigen::Vector3d::Zero()};
  const DofRoles roles = dof_roles(model, motion);
  hand::HandData rest = model.make_data();
  const std::vector<double> zeros(size_t(model.num_dofs()), 0.0);
  model.forward_kinematics(Eigen::Isometry3d::Identity(), zeros.data(), &rest);
  const auto& bones = model.bones();
  for (int p = bones[size_t(bone)].parent; p >= 0; p = bones[size_t(p)].parent) {
    for (int k = 0; k < bones[size_t(p)].num_dofs; ++k) {
      const int d = bones[size_t(p)].first_dof + k;
      if (roles.role[size_t(d)] != DofRoles::kFlexion) continue;
      const Eigen::Isometry3d& X_P = rest.X_WB[size_t(p)];
      const Eigen::Vector3d o = X_P.linear().transpose() *
                                (rest.X_WB[size_t(bone)].translation() - X_P.translation());
      const Eigen::Vector3d v = Eigen::Vector3d::Unit(model.dofs()[size_t(d)].axis).cross(o);
      if (v.norm() < 1e-9) continue;
      const Eigen::Vector3d palmar_B =
          rest.X_WB[size_t(bone)].linear().transpose() * (X_P.linear() * v.normalized());
      c.p_B = bones[size_t(bone)].radius * palmar_B;
      return c;
    }
  }
  return c;
}

double solve_touch(const hand::HandModel& model, const ContactPoint& ca, const ContactPoint& cb,
                   double target_m, std::vector<double>* angles, const JointLimits* limits) {
  const int bone_a = ca.bone, bone_b = cb.bone;
  std::vector<int> dofs = chain_dofs(model, bone_a);
  for (int d : chain_dofs(model, bone_b))
    if (std::find(dofs.begin(), dofs.end(), d) == dofs.end()) dofs.push_back(d);
  hand::HandData data = model.make_data();
  std::vector<double>& q = *angles;
  const std::vector<double> q0 = q;
  auto gap = [&](const std::vector<double>& x) {
    model.forward_kinematics(Eigen::Isometry3d::Identity(), x.data(), &data);
    return Eigen::Vector3d(data.X_WB[size_t(bone_a)] * ca.p_B - data.X_WB[size_t(bone_b)] * cb.p_B);
  };
  auto residual = [&](const std::vector<double>& x) {
    const Eigen::Vector3d g = gap(x);
    const double n = g.norm();
    return Eigen::Vector3d(n > 1e-12 ? Eigen::Vector3d(g * (1.0 - target_m / n)) : Eigen::Vector3d::Zero());
  };
  const int n = int(dofs.size());
  const double reg = 0.02;  // stay near the written pose (metres per radian)
  for (int it = 0; it < 100; ++it) {
    const Eigen::Vector3d r = residual(q);
    if (r.norm() < 2e-4) break;
    Eigen::MatrixXd J(3 + n, n);
    J.setZero();
    Eigen::VectorXd res(3 + n);
    res.head<3>() = r;
    for (int j = 0; j < n; ++j) {
      std::vector<double> qp = q;
      qp[size_t(dofs[size_t(j)])] += 1e-6;
      J.block<3, 1>(0, j) = (residual(qp) - r) / 1e-6;
      J(3 + j, j) = reg;
      res(3 + j) = reg * (q[size_t(dofs[size_t(j)])] - q0[size_t(dofs[size_t(j)])]);
    }
    const Eigen::VectorXd step =
        (J.transpose() * J + 1e-6 * Eigen::MatrixXd::Identity(n, n)).ldlt().solve(-J.transpose() * res);
    for (int j = 0; j < n; ++j) q[size_t(dofs[size_t(j)])] += step(j);
    if (limits)
      limits->clamp(q.data());
    else
      model.clamp_to_limits(q.data());
  }
  return gap(q).norm();
}

namespace {

// A gesture's "angles" list: [pattern, degrees] or [pattern, low, high] onto the DoFs whose
// names match.
void read_gesture_angles(core::TomlReader& g, const hand::HandModel& model, Gesture* out) {
  const int J = model.num_dofs();
  if (const toml::array* a = g.array("angles")) {
    for (const toml::node& e : *a) {
      const toml::array* pair = e.as_array();
      if (!pair || pair->size() < 2 || pair->size() > 3 || !(*pair)[0].is_string() ||
          !(*pair)[1].is_number() || (pair->size() == 3 && !(*pair)[2].is_number()))
        g.fail("angles", "must be a list of [\"dof pattern\", degrees] pairs or "
                         "[\"dof pattern\", low, high] triples");
      auto number = [&](size_t k) {
        const toml::node& v = (*pair)[k];
        return v.is_integer() ? double(v.as_integer()->get()) : v.as_floating_point()->get();
      };
      const std::string pat = (*pair)[0].as_string()->get();
      const double lo = number(1), hi = pair->size() == 3 ? number(2) : lo;
      for (double deg : {lo, hi})
        if (!std::isfinite(deg) || std::abs(deg) > 360.0)
          g.fail("angles", "pattern '" + pat + "': degrees must be finite and within +-360");
      if (hi < lo) g.fail("angles", "pattern '" + pat + "': low must not exceed high");
      int hits = 0;
      for (int d = 0; d < J; ++d) {
        if (glob_match(pat, model.dofs()[size_t(d)].name)) {
          out->angles[size_t(d)] = 0.5 * (lo + hi) * core::kRadPerDeg;
          out->half_range[size_t(d)] = 0.5 * (hi - lo) * core::kRadPerDeg;
          ++hits;
        }
      }
      if (hits == 0)
        g.fail("angles", "pattern '" + pat + "' matches no DoF of hand model '" + model.name() + "'");
    }
  }
}

// A gesture's [closure] table.
void read_gesture_closure(core::TomlReader& g, const std::string& source, const std::string& prefix,
                          const hand::HandModel& model, Gesture* out) {
  const int J = model.num_dofs();
  if (const toml::table* cl = g.table("closure")) {
    core::TomlReader c(*cl, source, prefix + ".closure");
    const std::string pat = c.get_string("dofs", "");
    out->closure_dofs.clear();
    for (int d = 0; d < J; ++d)
      if (glob_match(pat, model.dofs()[size_t(d)].name)) out->closure_dofs.push_back(d);
    if (out->closure_dofs.empty())
      c.fail("dofs", "pattern '" + pat + "' matches no DoF of hand model '" + model.name() + "'");
    out->closure = {1.0, 1.0};
    c.get_range("range", &out->closure.lo, &out->closure.hi);
    if (out->closure.lo < 0.0 || out->closure.hi > 2.0) c.fail("range", "must lie in [0, 2]");
    c.finish();
  }
}

// A gesture's [oscillate] table.
void read_gesture_oscillate(core::TomlReader& g, const std::string& source, const std::string& prefix,
                            const hand::HandModel& model, const MotionOptions& motion, Gesture* out) {
  const int J = model.num_dofs();
  if (const toml::table* osc = g.table("oscillate")) {
    core::TomlReader o(*osc, source, prefix + ".oscillate");
    const std::string pat = o.get_string("dofs", "");
    for (int d = 0; d < J; ++d)
      if (glob_match(pat, model.dofs()[size_t(d)].name)) out->oscillate_dofs.push_back(d);
    if (out->oscillate_dofs.empty())
      o.fail("dofs", "pattern '" + pat + "' matches no DoF of hand model '" + model.name() + "'");
    out->amplitude_rad = o.get_double("amplitude_deg", 15.0) * core::kRadPerDeg;
    out->frequency_hz = o.get_double("frequency_hz", 2.0);
    out->phase_step_rad = o.get_double("phase_step_deg", 60.0) * core::kRadPerDeg;
    if (out->amplitude_rad < 0.0 || out->amplitude_rad > core::kPi / 2)
      o.fail("amplitude_deg", "must be in [0, 90]");
    if (out->frequency_hz <= 0.0 || out->frequency_hz > 10.0)
      o.fail("frequency_hz", "must be in (0, 10]");
    o.finish();
    out->dof_phase = finger_order_phase(model, motion, out->phase_step_rad);
  }
}

}  // namespace

GestureLibrary parse_gestures(const std::string& toml_text, const std::string& source,
                              const hand::HandModel& model, const MotionOptions& motion) {
  const toml::table root = core::parse_toml_text(toml_text, source);
  core::TomlReader r(root, source, "");
  GestureLibrary lib;
  lib.source = source;
  Range default_hold{0.4, 1.2};
  double touch_margin_mm = 2.0;
  if (const toml::table* d = r.table("defaults")) {
    core::TomlReader dr(*d, source, "defaults");
    dr.get_range("hold_s", &default_hold.lo, &default_hold.hi);
    touch_margin_mm = dr.get_double("touch_margin_mm", touch_margin_mm);
    if (touch_margin_mm < 0.0 || touch_margin_mm > 50.0)
      dr.fail("touch_margin_mm", "must be in [0, 50]");
    dr.finish();
  }
  const toml::array* arr = r.array("gesture");
  r.finish();
  if (!arr || arr->empty()) throw core::InputError(source, "no [[gesture]] defined");
  const int J = model.num_dofs();
  const JointLimits limits = motion_limits(model, motion);
  int index = 0;
  for (const toml::node& n : *arr) {
    const toml::table* t = n.as_table();
    const std::string prefix = "gesture[" + std::to_string(index++) + "]";
    if (!t) throw core::InputError(source, "'" + prefix + "' must be a table ([[gesture]])");
    core::TomlReader g(*t, source, prefix);
    Gesture out;
    out.name = g.get_string("name", "");
    if (out.name.empty()) g.fail("name", "must be set");
    if (lib.find(out.name)) g.fail("name", "'" + out.name + "' is defined twice");
    out.weight = g.get_double("weight", 1.0);
    if (out.weight < 0.0) g.fail("weight", "must be >= 0");
    out.hold_s = default_hold;
    g.get_range("hold_s", &out.hold_s.lo, &out.hold_s.hi);
    if (out.hold_s.lo < 0.0) g.fail("hold_s", "must be >= 0");
    const std::string base = g.get_string("base", "");
    if (!base.empty()) {
      const Gesture* b = lib.find(base);
      if (!b) g.fail("base", "'" + base + "' is not a gesture defined before this one");
      out.angles = b->angles;
      out.half_range = b->half_range;
      out.closure_dofs = b->closure_dofs;
      out.closure = b->closure;
    } else {
      out.angles.assign(size_t(J), 0.0);
      out.half_range.assign(size_t(J), 0.0);
    }
    read_gesture_angles(g, model, &out);
    limits.clamp(out.angles.data());
    const std::vector<std::string> touch = g.get_strings("touch", {});
    if (!touch.empty()) {
      if (touch.size() != 2 || touch[0] == touch[1])
        g.fail("touch", "must name two different bones");
      const int a = model.bone_index(touch[0]), b = model.bone_index(touch[1]);
      if (a < 0 || b < 0)
        g.fail("touch", "bone '" + (a < 0 ? touch[0] : touch[1]) + "' is not in hand model '" +
                            model.name() + "'");
      out.touch_distance_m = solve_touch(model, finger_pad(model, motion, a),
                                         finger_pad(model, motion, b), touch_margin_mm / core::kMmPerM,
                                         &out.angles, &limits);
    }
    read_gesture_closure(g, source, prefix, model, &out);
    read_gesture_oscillate(g, source, prefix, model, motion, &out);
    g.finish();
    lib.gestures.push_back(std::move(out));
  }
  double total = 0.0;
  for (const Gesture& g : lib.gestures) total += g.weight;
  if (total <= 0.0) throw core::InputError(source, "every gesture has weight 0");
  return lib;
}

GestureLibrary load_gestures(const std::string& path, const hand::HandModel& model,
                             const MotionOptions& motion) {
  return parse_gestures(core::read_text_file(path), path, model, motion);
}

}  // namespace fingertrack::sim
