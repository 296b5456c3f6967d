#include "fingertrack/hand/model_view.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "fingertrack/core/error.h"
#include "fingertrack/core/units.h"

namespace fingertrack::hand {
namespace {

constexpr double kDeg = core::kDegPerRad;

std::string fmt(const char* f, double a) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, a);
  return buf;
}

std::string mm3(const Eigen::Vector3d& v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "[%.1f, %.1f, %.1f] mm", v.x() * 1e3, v.y() * 1e3, v.z() * 1e3);
  return buf;
}

std::string pad(std::string s, size_t n) {
  if (s.size() < n) s.resize(n, ' ');
  return s;
}

struct Rest {
  std::vector<Eigen::Vector3d> joint;   // per bone, in H
  std::vector<Eigen::Vector3d> marker;  // per marker, in H
};

Rest rest_pose(const HandModel& m) {
  HandData d = m.make_data();
  const std::vector<double> zeros(size_t(m.num_dofs()), 0.0);
  m.forward_kinematics(Eigen::Isometry3d::Identity(), zeros.data(), &d);
  Rest r;
  for (int b = 0; b < m.num_bones(); ++b) r.joint.push_back(d.X_WB[size_t(b)].translation());
  for (int i = 0; i < m.num_markers(); ++i) r.marker.push_back(d.p_WM.col(i));
  return r;
}

}  // namespace

Eigen::Vector3d back_of_hand_H(const HandModel& m) {
  Eigen::Vector3d B = m.length_axis_H().cross(m.width_axis_H()).normalized();
  const std::vector<int> align = m.alignment_markers();
  if (align.empty()) return B;
  const Rest rest = rest_pose(m);
  Eigen::Vector3d palm = Eigen::Vector3d::Zero(), marks = Eigen::Vector3d::Zero();
  int np = 0;
  for (int b = 1; b < m.num_bones(); ++b)
    if (m.bones()[size_t(b)].parent == 0) {
      palm += rest.joint[size_t(b)];
      ++np;
    }
  if (np == 0) palm = rest.joint[0];  // only the root: the wrist
  else palm /= np;
  for (int i : align) marks += rest.marker[size_t(i)] / double(align.size());
  return (marks - palm).dot(B) < 0 ? Eigen::Vector3d(-B) : B;
}

namespace {

// The model as text: bones with their DoF limits, markers at rest, sensors.
std::string describe(const HandModel& m, const Rest& rest, const std::vector<int>& align) {
  std::string t;
  t += "model " + m.name() + " (" + m.hand_side() + " hand): " + std::to_string(m.num_bones()) + " bones, " +
       std::to_string(m.num_dofs()) + " DoFs, " + std::to_string(m.num_markers()) + " markers (" +
       std::to_string(align.size()) + " alignment), " + std::to_string(m.num_sensors()) + " sensors\n";
  t += "bones (joint offset from the parent joint; DoF limits in degrees):\n";
  static const char* kAxis = "xyz";
  for (int b = 0; b < m.num_bones(); ++b) {
    const BoneSpec& bs = m.bones()[size_t(b)];
    std::string line = "  " + pad(bs.name, 12);
    if (bs.parent < 0) {
      line += "root (the hand frame H at the wrist)";
    } else {
      line += pad("parent " + m.bones()[size_t(bs.parent)].name, 17) +
              pad(bs.finger.empty() ? "palm" : bs.finger, 7) + fmt("%6.1f mm", bs.offset_P.norm() * 1e3);
      if (bs.num_dofs == 0) line += "  end site";
      for (int k = 0; k < bs.num_dofs; ++k) {
        const DofSpec& d = m.dofs()[size_t(bs.first_dof + k)];
        char buf[64];
        std::snprintf(buf, sizeof buf, "  %c [%.0f, %.0f]", kAxis[d.axis], d.lower * kDeg, d.upper * kDeg);
        line += buf;
      }
    }
    t += line + "\n";
  }
  t += "markers (rest position in H):\n";
  for (int i = 0; i < m.num_markers(); ++i) {
    const MarkerSpec& mk = m.markers()[size_t(i)];
    t += "  " + pad(mk.name, 14) + pad("on " + m.bones()[size_t(mk.bone)].name, 14) + mm3(rest.marker[size_t(i)]) +
         (mk.alignment ? "  alignment" : "") + "\n";
  }
  if (m.num_sensors() > 0) {
    t += "sensors:\n";
    for (const SensorSpec& s : m.sensors()) t += "  " + pad(s.name, 22) + "on " + m.bones()[size_t(s.bone)].name + "\n";
  }

  return t;
}

void check_alignment_markers(const Rest& rest, const std::vector<int>& align, std::vector<std::string>* warnings) {
  if (align.size() < 3) {
    warnings->push_back(std::to_string(align.size()) +
                         " alignment markers: at least 3 rigid back-of-hand markers are needed for the hand pose");
  } else {
    double best = 0;  // largest triangle among the alignment markers
    for (size_t a = 0; a < align.size(); ++a)
      for (size_t b = a + 1; b < align.size(); ++b)
        for (size_t d = b + 1; d < align.size(); ++d) {
          const Eigen::Vector3d p = rest.marker[size_t(align[a])], q = rest.marker[size_t(align[b])],
                                r = rest.marker[size_t(align[d])];
          best = std::max(best, 0.5 * (q - p).cross(r - p).norm());
        }
    if (best < 2e-4)  // 2 cm^2: e.g. 4 cm x 1 cm
      warnings->push_back("the alignment markers span at most " + fmt("%.1f", best * 1e4) +
                           " cm^2: (nearly) collinear, the hand orientation is poorly defined");
  }
}

void check_marker_spacing(const HandModel& m, const Rest& rest, std::vector<std::string>* warnings) {
  for (int i = 0; i < m.num_markers(); ++i)
    for (int j = i + 1; j < m.num_markers(); ++j) {
      const double d = (rest.marker[size_t(i)] - rest.marker[size_t(j)]).norm();
      if (d < 0.005)
        warnings->push_back("markers " + m.markers()[size_t(i)].name + " and " + m.markers()[size_t(j)].name +
                             " are " + fmt("%.1f", d * 1e3) + " mm apart at rest (easily swapped)");
    }
}

// Markers inside a bone capsule.
void check_capsules(const HandModel& m, const Rest& rest, std::vector<std::string>* warnings) {
  for (int b = 1; b < m.num_bones(); ++b) {
    const BoneSpec& bs = m.bones()[size_t(b)];
    if (bs.radius <= 0 || bs.parent < 0) continue;
    const Eigen::Vector3d a = rest.joint[size_t(bs.parent)], e = rest.joint[size_t(b)];
    const double len2 = (e - a).squaredNorm();
    for (int i = 0; i < m.num_markers(); ++i) {
      const Eigen::Vector3d p = rest.marker[size_t(i)];
      const double s = len2 > 0 ? std::clamp((p - a).dot(e - a) / len2, 0.0, 1.0) : 0.0;
      const double dist = (p - (a + s * (e - a))).norm();
      if (dist > bs.radius) continue;
      // The capsules only serve the simulator (its occlusion test, where a marker inside one is
      // never seen, and grasp contacts); fusion and tracking do not use them. A fit that pulls
      // a marker onto the bone axis points to a wrong marker-to-bone assignment or to a fit
      // without flat-hand frames.
      std::string remedy;
      if (dist < 0.003)
        remedy = "; the marker sits on the bone's axis: check that it is on bone " +
                 m.bones()[size_t(m.markers()[size_t(i)].bone)].name +
                 " (mapping), and refit with a flat-hand pose (model fit --calibration-pose)";
      else
        remedy = "; it only matters to the simulator (occlusion test, grasp contacts): set radius = " +
                 fmt("%.4f", std::floor((dist - 0.0005) * 1e4) / 1e4) + " in [[bone]] " + bs.name +
                 " (the marker is " + fmt("%.1f", dist * 1e3) + " mm from the axis), or move the marker out";
      warnings->push_back("marker " + m.markers()[size_t(i)].name + " lies inside the capsule of " + bs.name +
                           " (radius " + fmt("%.1f", bs.radius * 1e3) + " mm)" + remedy);
    }
  }
}

void check_handedness(const HandModel& m, const Rest& rest, const std::vector<int>& align, std::vector<std::string>* warnings) {
  // Handedness: seen from the back of the hand (the alignment markers' side), fingers up, a
  // right hand has its thumb on the left. Coordinates are right-handed everywhere in this
  // toolkit, so a mismatch is a mislabelled model, or numbers taken from left-handed
  // coordinates (as Unity's), which show the mirror image.
  if (!align.empty()) {
    const Eigen::Vector3d L = m.length_axis_H(), B = back_of_hand_H(m);
    Eigen::Vector3d palm = Eigen::Vector3d::Zero(), thumb = Eigen::Vector3d::Zero();
    int np = 0, nt = 0;
    for (int b = 1; b < m.num_bones(); ++b) {
      if (m.bones()[size_t(b)].parent != 0) continue;
      palm += rest.joint[size_t(b)];
      ++np;
      if (m.bones()[size_t(b)].finger == "thumb") {
        thumb += rest.joint[size_t(b)];
        ++nt;
      }
    }
    if (np > 1 && nt > 0) {
      palm /= np;
      thumb /= nt;
      const bool thumb_left = (thumb - palm).dot(L.cross(B)) < 0;
      const std::string geometry = thumb_left ? "right" : "left";
      if (geometry != m.hand_side())
        warnings->push_back("hand = \"" + m.hand_side() + "\" but the geometry is a " + geometry +
                             " hand (thumb side seen from the alignment markers): set hand = \"" + geometry +
                             "\" if the numbers are right; numbers from left-handed coordinates (as Unity's) show "
                             "the mirror image, and `fingertrack model mirror` gives the other hand");
    }
  }
}

void check_observed_bones(const HandModel& m, std::vector<std::string>* warnings) {
  // A bone with DoFs is observed only through markers on it or below it.
  std::vector<int> below(size_t(m.num_bones()), 0);
  for (const MarkerSpec& mk : m.markers())
    for (int b = mk.bone; b >= 0; b = m.bones()[size_t(b)].parent) ++below[size_t(b)];
  for (int b = 1; b < m.num_bones(); ++b)
    if (m.bones()[size_t(b)].num_dofs > 0 && below[size_t(b)] == 0)
      warnings->push_back("no marker on or below bone " + m.bones()[size_t(b)].name +
                           ": its angles are not observed by the markers");
}

}  // namespace

HandModelCheck check_hand_model(const HandModel& m) {
  HandModelCheck c;
  const Rest rest = rest_pose(m);
  const std::vector<int> align = m.alignment_markers();
  std::string& t = c.text;
  t += describe(m, rest, align);
  // Plausibility.
  check_alignment_markers(rest, align, &c.warnings);
  check_marker_spacing(m, rest, &c.warnings);
  check_capsules(m, rest, &c.warnings);
  check_handedness(m, rest, align, &c.warnings);
  check_observed_bones(m, &c.warnings);
  if (c.warnings.empty()) {
    t += "checks: ok\n";
  } else {
    t += "warnings:\n";
    for (const std::string& w : c.warnings) t += "  " + w + "\n";
  }
  return c;
}

void RestPoseViewOptions::validate() const {
  FT_CHECK_INPUT(panel_px >= 120 && panel_px <= 4000, "view options", "panel_px = ", panel_px,
                 ": must be in [120, 4000]");
}

core::Image render_rest_pose(const HandModel& m, const RestPoseViewOptions& o) {
  o.validate();
  const Rest rest = rest_pose(m);
  const Eigen::Vector3d L = m.length_axis_H(), W = m.width_axis_H();
  const Eigen::Vector3d B = back_of_hand_H(m);  // toward the back of the hand
  struct View {
    const char* name;
    Eigen::Vector3d right, up;  // the viewer looks along -(right x up)
  };
  const Eigen::Vector3d back_right = -B.cross(L);  // right x L = B: seen from the back
  const View views[3] = {{"top: the back of the hand", back_right, L},
                         {"side: the back to the right", B, L},
                         {"front: from the fingertips", B.cross(L), B}};
  // One scale for every view: the largest extent along any model axis.
  std::vector<Eigen::Vector3d> pts = rest.joint;
  pts.insert(pts.end(), rest.marker.begin(), rest.marker.end());
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  for (const Eigen::Vector3d& p : pts) {
    const Eigen::Vector3d q(p.dot(W), p.dot(L), p.dot(B));
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  const Eigen::Vector3d mid = 0.5 * (lo + hi);
  const Eigen::Vector3d centre = mid.x() * W + mid.y() * L + mid.z() * B;
  const double extent = std::max(0.02, (hi - lo).maxCoeff());
  const int P = o.panel_px, header = 24;
  const double ppm = 0.8 * P / extent;
  core::Image img(3 * P, P + header);
  const core::Rgb ink{40, 40, 40}, bone{120, 120, 120}, marker{200, 40, 40}, align{30, 90, 200}, grey{190, 190, 190};
  img.text(6, 6, o.title.empty() ? m.name() + " (" + m.hand_side() + " hand), rest pose" : o.title, ink, 2);
  for (int v = 0; v < 3; ++v) {
    const View& view = views[v];
    const int x0 = v * P, y0 = header;
    img.rect(x0 + 2, y0 + 2, x0 + P - 3, y0 + P - 3, grey);
    img.text(x0 + 8, y0 + 8, view.name, ink);
    auto px = [&](const Eigen::Vector3d& p, double* x, double* y) {
      *x = x0 + P / 2.0 + (p - centre).dot(view.right) * ppm;
      *y = y0 + P / 2.0 - (p - centre).dot(view.up) * ppm;
    };
    for (int b = 1; b < m.num_bones(); ++b) {
      double ax, ay, bx, by;
      px(rest.joint[size_t(m.bones()[size_t(b)].parent)], &ax, &ay);
      px(rest.joint[size_t(b)], &bx, &by);
      img.line(ax, ay, bx, by, bone, 3);
    }
    for (const Eigen::Vector3d& j : rest.joint) {
      double x, y;
      px(j, &x, &y);
      img.disc(x, y, 2.5, ink);
    }
    for (int i = 0; i < m.num_markers(); ++i) {
      double x, y;
      px(rest.marker[size_t(i)], &x, &y);
      img.disc(x, y, 4, m.markers()[size_t(i)].alignment ? align : marker);
      if (o.labels) img.text(int(x) + 6, int(y) - 3, m.markers()[size_t(i)].name, ink);
    }
    // 1 cm scale bar.
    const int bar = int(std::lround(0.01 * ppm));
    img.line(x0 + 10, y0 + P - 14, x0 + 10 + bar, y0 + P - 14, ink, 2);
    img.text(x0 + 14 + bar, y0 + P - 17, "1 cm", ink);
  }
  return img;
}

}  // namespace fingertrack::hand
