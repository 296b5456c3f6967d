#include "fingertrack/sim/optics.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "fingertrack/core/error.h"
#include "fingertrack/core/units.h"

namespace fingertrack::sim {
namespace {

// Squared distance between segments p + s d1 (s in [0, 1]) and q + t d2 (t in [0, 1])
// (Ericson, Real-Time Collision Detection, 5.1.9).
double segment_distance2(const Eigen::Vector3d& p, const Eigen::Vector3d& d1,
                         const Eigen::Vector3d& q, const Eigen::Vector3d& d2) {
  const Eigen::Vector3d r = p - q;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s, t;
  if (e <= 1e-18) {  // capsule of zero length: a sphere
    s = std::clamp(-d1.dot(r) / a, 0.0, 1.0);
    t = 0.0;
  } else {
    const double c = d1.dot(r), b = d1.dot(d2);
    const double denom = a * e - b * b;
    s = denom > 1e-18 * a * e ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
    t = (b * s + f) / e;
    if (t < 0.0) {
      t = 0.0;
      s = std::clamp(-c / a, 0.0, 1.0);
    } else if (t > 1.0) {
      t = 1.0;
      s = std::clamp((b - c) / a, 0.0, 1.0);
    }
  }
  return (r + d1 * s - d2 * t).squaredNorm();
}

// Segment p + s d, s in [0, 1], against the axis-aligned box |x_k| <= h_k (slab test).
bool segment_hits_box(const Eigen::Vector3d& p, const Eigen::Vector3d& d,
                      const Eigen::Vector3d& h) {
  double t0 = 0.0, t1 = 1.0;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-15) {
      if (std::abs(p[k]) > h[k]) return false;
      continue;
    }
    const double inv = 1.0 / d[k];
    double ta = (-h[k] - p[k]) * inv, tb = (h[k] - p[k]) * inv;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

}  // namespace

std::vector<Camera> make_cameras(const CameraOptions& o) {
  std::vector<Camera> cams;
  const double cos_half = std::cos(0.5 * o.fov_deg * core::kRadPerDeg);
  auto add = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& look_at) {
    Camera c;
    c.p_W = p;
    c.axis_W = (look_at - p).normalized();
    c.cos_half_fov = cos_half;
    c.range_m = o.range_m;
    cams.push_back(c);
  };
  for (const CameraRing& r : o.rings) {
    for (int i = 0; i < r.count; ++i) {
      const double az = (r.phase_deg + 360.0 * i / r.count) * core::kRadPerDeg;
      add(Eigen::Vector3d(r.look_at.x() + r.radius * std::cos(az),
                          r.look_at.y() + r.radius * std::sin(az), r.height),
          r.look_at);
    }
  }
  for (const CameraSpec& c : o.cameras) add(c.position, c.look_at);
  return cams;
}

OcclusionGeometry make_occlusion_geometry(const hand::HandModel& model, const HandAxes& axes,
                                          const OpticsOptions& o) {
  OcclusionGeometry g;
  const auto& bones = model.bones();
  hand::HandData rest = model.make_data();
  const std::vector<double> zeros(size_t(model.num_dofs()), 0.0);
  model.forward_kinematics(Eigen::Isometry3d::Identity(), zeros.data(), &rest);

  // Palm slab around the root joint and the joints attached to it (thumb left out: its
  // base may sit well outside the palm), in the root (hand) frame.
  for (size_t b = 0; b < bones.size(); ++b)
    if (bones[b].parent < 0) g.palm_bone = int(b);
  FT_ASSERT(g.palm_bone >= 0, "hand model without a root bone");
  auto is_palm = [&](int b) { return b >= 0 && bones[size_t(b)].finger.empty(); };
  Eigen::Matrix3d R_HP;
  R_HP << axes.length_H, axes.width_H, axes.dorsal_H;
  std::vector<Eigen::Vector3d> pts{rest.X_WB[size_t(g.palm_bone)].translation()};
  for (size_t b = 0; b < bones.size(); ++b)
    if (is_palm(bones[b].parent) && !bones[b].finger.empty() && bones[b].finger != "thumb")
      pts.push_back(rest.X_WB[b].translation());
  const bool slab = pts.size() >= 3 && o.palm_thickness_mm > 0.0;
  if (slab) {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
    for (const Eigen::Vector3d& p : pts) {
      const Eigen::Vector3d l = R_HP.transpose() * p;
      lo = lo.cwiseMin(l);
      hi = hi.cwiseMax(l);
    }
    const double margin = o.palm_margin_mm / core::kMmPerM;
    const double mid_n = 0.5 * (lo.z() + hi.z());
    Eigen::Vector3d c_P(0.5 * (lo.x() + hi.x()), 0.5 * (lo.y() + hi.y()), mid_n);
    g.half_extent = Eigen::Vector3d(0.5 * (hi.x() - lo.x()) + margin,
                                    0.5 * (hi.y() - lo.y()) + margin,
                                    0.5 * o.palm_thickness_mm / core::kMmPerM);
    g.R_BP = R_HP;  // the root frame is H
    g.c_BP = R_HP * c_P;
  } else {
    g.palm_bone = -1;
  }
  auto inside_slab = [&](const Eigen::Vector3d& p_H) {
    if (g.palm_bone < 0) return false;
    const Eigen::Vector3d l = g.R_BP.transpose() * (p_H - g.c_BP);
    return (l.cwiseAbs() - g.half_extent).maxCoeff() <= 1e-3;
  };

  for (size_t b = 0; b < bones.size(); ++b) {
    const hand::BoneSpec& bone = bones[b];
    if (bone.parent < 0 || bone.radius <= 0.0) continue;
    // Links that lie wholly inside the slab (metacarpals) add nothing to it.
    if (inside_slab(rest.X_WB[size_t(bone.parent)].translation()) &&
        inside_slab(rest.X_WB[b].translation()))
      continue;
    OcclusionGeometry::Capsule c;
    c.from_bone = bone.parent;
    c.to_bone = int(b);
    c.radius = o.capsule_scale * bone.radius;
    g.capsules.push_back(c);
  }
  FT_ASSERT(g.capsules.size() <= 64, "occlusion model supports at most 64 capsules, the model has ",
            g.capsules.size());

  const double cos_palm = o.facing_max_deg >= 180.0 ? -2.0 : std::cos(o.facing_max_deg * core::kRadPerDeg);
  const double cos_finger =
      o.finger_facing_max_deg >= 180.0 ? -2.0 : std::cos(o.finger_facing_max_deg * core::kRadPerDeg);
  for (const hand::MarkerSpec& m : model.markers()) {
    uint64_t mask = 0;
    for (size_t i = 0; i < g.capsules.size(); ++i)
      if (g.capsules[i].to_bone == m.bone || g.capsules[i].from_bone == m.bone)
        mask |= uint64_t(1) << i;
    g.marker_excluded.push_back(mask);
    const bool on_palm = is_palm(m.bone) || is_palm(bones[size_t(m.bone)].parent);
    g.marker_on_palm.push_back(on_palm ? 1 : 0);
    g.normal_B.push_back(rest.X_WB[size_t(m.bone)].rotation().transpose() * axes.dorsal_H);
    g.cos_facing.push_back(on_palm ? cos_palm : cos_finger);
  }
  return g;
}

OpticalModel::OpticalModel(const hand::HandModel& model, const HandAxes& axes,
                           const OpticsOptions& options, const CameraOptions& cameras, double fps,
                           std::vector<Eigen::Vector3d> marker_offsets_B)
    : model_(model),
      options_(options),
      cameras_(make_cameras(cameras)),
      geom_(make_occlusion_geometry(model, axes, options)),
      offsets_B_(std::move(marker_offsets_B)) {
  if (offsets_B_.empty())
    for (const hand::MarkerSpec& m : model.markers()) offsets_B_.push_back(m.p_BM);
  FT_ASSERT(int(offsets_B_.size()) == model.num_markers(), "marker offsets: ", offsets_B_.size(),
            " for ", model.num_markers(), " markers");
  p_drop_start_ = options.dropout_rate_hz / fps;
  p_drop_end_ = std::min(1.0, 1.0 / (options.dropout_mean_s * fps));
  const size_t nc = geom_.capsules.size();
  cap_a_.resize(nc);
  cap_d_.resize(nc);
  sphere_c_.resize(nc);
  cap_len2_.resize(nc);
  sphere_r2_.resize(nc);
  cap_r2_.resize(nc);
  for (size_t i = 0; i < nc; ++i) cap_r2_[i] = geom_.capsules[i].radius * geom_.capsules[i].radius;
  R_WBm_.resize(offsets_B_.size());
  p_true_.resize(3, Eigen::Index(offsets_B_.size()));
  dropout_.assign(offsets_B_.size(), 0);
}

void OpticalModel::true_markers(const hand::HandData& data, Eigen::Matrix3Xd* p_WM) const {
  const auto& markers = model_.markers();
  for (size_t m = 0; m < markers.size(); ++m)
    p_WM->col(Eigen::Index(m)) = data.X_WB[size_t(markers[m].bone)] * offsets_B_[m];
}

void OpticalModel::set_pose(const hand::HandData& data) {
  for (size_t i = 0; i < geom_.capsules.size(); ++i) {
    const auto& c = geom_.capsules[i];
    const Eigen::Vector3d a = data.X_WB[size_t(c.from_bone)].translation();
    const Eigen::Vector3d d = data.X_WB[size_t(c.to_bone)].translation() - a;
    cap_a_[i] = a;
    cap_d_[i] = d;
    sphere_c_[i] = a + 0.5 * d;
    const double r = 0.5 * d.norm() + c.radius;
    sphere_r2_[i] = r * r;
  }
  if (geom_.palm_bone >= 0) {
    const Eigen::Isometry3d& X = data.X_WB[size_t(geom_.palm_bone)];
    R_WP_ = X.linear() * geom_.R_BP;
    c_WP_ = X * geom_.c_BP;
  }
  const auto& markers = model_.markers();
  for (size_t m = 0; m < markers.size(); ++m) R_WBm_[m] = data.X_WB[size_t(markers[m].bone)].linear();
}

bool OpticalModel::segment_blocked(int m, const Eigen::Vector3d& from,
                                   const Eigen::Vector3d& to) const {
  const Eigen::Vector3d d = to - from;
  const double len = d.norm();
  if (len < 1e-12) return false;
  const Eigen::Vector3d u = d / len;
  const uint64_t excluded = geom_.marker_excluded[size_t(m)];
  for (size_t i = 0; i < cap_a_.size(); ++i) {
    if ((excluded >> i) & 1u) continue;
    if (cap_r2_[i] <= 0.0) continue;
    // Bounding-sphere early out: most links are nowhere near the line of sight.
    const Eigen::Vector3d w = sphere_c_[i] - from;
    const double t = std::clamp(w.dot(u), 0.0, len);
    if ((w - t * u).squaredNorm() > sphere_r2_[i]) continue;
    if (segment_distance2(from, d, cap_a_[i], cap_d_[i]) >= cap_r2_[i]) continue;
    // A marker inside another link means the simulated hand interpenetrates (fingers
    // pressed together): the LED then sits on that link's surface, which hides it only
    // from the half-space behind the surface.
    const double e = cap_d_[i].squaredNorm();
    const double s = e > 1e-18 ? std::clamp((from - cap_a_[i]).dot(cap_d_[i]) / e, 0.0, 1.0) : 0.0;
    const Eigen::Vector3d out = from - (cap_a_[i] + s * cap_d_[i]);
    if (out.squaredNorm() >= cap_r2_[i] || out.dot(u) < 0.0) return true;
  }
  if (geom_.palm_bone >= 0 && !geom_.marker_on_palm[size_t(m)]) {
    const Eigen::Vector3d p = R_WP_.transpose() * (from - c_WP_);
    const Eigen::Vector3d dl = R_WP_.transpose() * d;
    if (segment_hits_box(p, dl, geom_.half_extent)) {
      const Eigen::Vector3d depth = geom_.half_extent - p.cwiseAbs();
      if (depth.minCoeff() < 0.0) return true;  // starts outside: a real hit
      int k;
      depth.minCoeff(&k);  // inside: the nearest face is the surface it rests on
      if (dl[k] * p[k] < 0.0) return true;
    }
  }
  return false;
}

int OpticalModel::camera_count(int m, const Eigen::Vector3d& p_W, int limit) const {
  const double cos_facing = geom_.cos_facing[size_t(m)];
  const Eigen::Vector3d n_W =
      cos_facing > -1.5 ? Eigen::Vector3d(R_WBm_[size_t(m)] * geom_.normal_B[size_t(m)])
                        : Eigen::Vector3d::Zero();
  int count = 0;
  for (const Camera& cam : cameras_) {
    const Eigen::Vector3d to_cam = cam.p_W - p_W;
    const double dist = to_cam.norm();
    if (dist > cam.range_m || dist < 1e-9) continue;
    if (-to_cam.dot(cam.axis_W) < cam.cos_half_fov * dist) continue;  // outside the cone
    if (cos_facing > -1.5 && n_W.dot(to_cam) < cos_facing * dist) continue;
    if (segment_blocked(m, p_W, cam.p_W)) continue;
    if (++count >= limit) break;
  }
  return count;
}

void OpticalModel::observe(const hand::HandData& data, Rng& rng, float* p_out, uint8_t* visible_out,
                           Eigen::Matrix3Xd* p_true) {
  true_markers(data, &p_true_);
  if (options_.occlusion) set_pose(data);
  const double noise = options_.noise_mm / core::kMmPerM;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int m = 0; m < int(offsets_B_.size()); ++m) {
    const Eigen::Vector3d p = p_true_.col(m);
    bool vis = !options_.occlusion ||
               camera_count(m, p, options_.min_cameras) >= options_.min_cameras;
    // Markov on/off dropouts (LED / radio), independent of the geometry.
    uint8_t& drop = dropout_[size_t(m)];
    if (drop) {
      if (rng.bernoulli(p_drop_end_)) drop = 0;
    } else if (p_drop_start_ > 0.0 && rng.bernoulli(p_drop_start_)) {
      drop = 1;
    }
    vis = vis && !drop;
    visible_out[m] = vis ? 1 : 0;
    for (int k = 0; k < 3; ++k)
      p_out[3 * m + k] = vis ? float(p[k] + (noise > 0.0 ? noise * rng.normal() : 0.0)) : nan;
  }
  if (p_true) *p_true = p_true_;
}

}  // namespace fingertrack::sim
