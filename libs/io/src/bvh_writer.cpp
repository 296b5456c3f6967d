// BVH writer. Joints are written depth first from each root, and the frame values follow
// the same order, so a joint list in file order (as the reader makes it) comes back as is.
#include <cctype>
#include <charconv>
#include <cmath>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/rotation.h"
#include "fingertrack/core/units.h"
#include "fingertrack/io/bvh.h"

namespace fingertrack::io {

namespace {

void append_fixed(std::string& out, double v, int decimals) {
  char buf[400];  // the longest fixed double: 309 integer digits, sign, point, 12 decimals
  if (std::abs(v) < 0.5 * std::pow(10.0, -decimals)) v = 0.0;  // no "-0.000000"
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, decimals);
  FT_ASSERT(r.ec == std::errc(), "number does not fit the format buffer");
  out.append(buf, r.ptr);
}

void append_shortest(std::string& out, double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  FT_ASSERT(r.ec == std::errc(), "number does not fit the format buffer");
  out.append(buf, r.ptr);
}

struct Writer {
  const GloveRecording& g;
  const BvhWriteOptions& opt;
  std::string out;
  std::vector<std::vector<int>> children;
  std::vector<int> order;  // joints in the order written

  void indent(int depth) { out.append(size_t(depth), '\t'); }
  void offset(const Eigen::Vector3d& o, int depth) {
    indent(depth);
    out += "OFFSET";
    for (int k = 0; k < 3; ++k) {
      out += ' ';
      append_fixed(out, o[k] / opt.metres_per_unit, opt.decimals);
    }
    out += '\n';
  }
  void joint(int j, int depth) {
    const GloveJoint& jt = g.joints[size_t(j)];
    order.push_back(j);
    indent(depth);
    out += (jt.parent < 0 ? "ROOT " : "JOINT ") + jt.name + "\n";
    indent(depth);
    out += "{\n";
    offset(jt.offset_P, depth + 1);
    indent(depth + 1);
    out += "CHANNELS " + std::to_string(jt.channels.size());
    for (BvhChannel c : jt.channels) out += std::string(" ") + to_string(c);
    out += '\n';
    for (int c : children[size_t(j)]) joint(c, depth + 1);
    for (const Eigen::Vector3d& e : jt.end_sites_P) {
      indent(depth + 1);
      out += "End Site\n";
      indent(depth + 1);
      out += "{\n";
      offset(e, depth + 2);
      indent(depth + 1);
      out += "}\n";
    }
    indent(depth);
    out += "}\n";
  }
};

// Angles (radians) for the joint's rotation channels in listed order. With fewer than
// three rotation channels the missing axes are appended to complete an Euler order, and
// their angles must vanish.
bool rotation_to_channels(const Eigen::Matrix3d& R, const GloveJoint& jt, double* angles) {
  int axes[3];
  int n = 0;
  for (BvhChannel c : jt.channels)
    if (is_rotation(c)) axes[n++] = channel_axis(c);
  const int listed = n;
  for (int a = 0; a < 3 && n < 3; ++a) {
    bool used = false;
    for (int i = 0; i < n; ++i) used = used || axes[i] == a;
    if (!used) axes[n++] = a;
  }
  const Eigen::Vector3d e = core::matrix_to_euler(R, core::euler_order_from_axes(axes[0], axes[1], axes[2]));
  for (int i = 0; i < listed; ++i) angles[i] = e[i];
  if (listed == 3) return true;
  // Check the whole rotation is reproduced (robust at gimbal lock too).
  Eigen::Matrix3d Rc = Eigen::Matrix3d::Identity();
  for (int i = 0; i < listed; ++i) Rc = Rc * core::axis_rotation(axes[i], e[i]);
  return (Rc - R).cwiseAbs().maxCoeff() < 1e-6;
}

}  // namespace

void BvhWriteOptions::validate() const {
  FT_CHECK_INPUT(std::isfinite(metres_per_unit) && metres_per_unit > 0, "BvhWriteOptions",
                 "metres_per_unit is ", metres_per_unit, "; expected a positive number");
  FT_CHECK_INPUT(decimals >= 1 && decimals <= 12, "BvhWriteOptions", "decimals is ", decimals,
                 "; expected 1 to 12");
}

std::string bvh_to_string(const GloveRecording& g, const BvhWriteOptions& options,
                          const std::string& where) {
  options.validate();
  validate_glove_recording(g, where);
  for (const GloveJoint& j : g.joints) {
    bool ok = !std::isspace(static_cast<unsigned char>(j.name.front())) &&
              !std::isspace(static_cast<unsigned char>(j.name.back())) && j.name.back() != '{';
    for (char ch : j.name) ok = ok && ch != '\n' && ch != '\r';
    FT_CHECK_INPUT(ok, where, "joint name '", j.name,
                   "' has a line break, edge blanks or a final '{', which BVH cannot store");
  }
  Writer w{g, options, {}, std::vector<std::vector<int>>(g.joints.size()), {}};
  for (size_t j = 0; j < g.joints.size(); ++j)
    if (g.joints[j].parent >= 0) w.children[size_t(g.joints[j].parent)].push_back(int(j));
  w.out = "HIERARCHY\n";
  for (size_t j = 0; j < g.joints.size(); ++j)
    if (g.joints[j].parent < 0) w.joint(int(j), 0);
  w.out += "MOTION\nFrames: " + std::to_string(g.num_frames()) + "\nFrame Time: ";
  append_shortest(w.out, g.frame_time_s);
  w.out += '\n';
  for (int64_t t = 0; t < g.num_frames(); ++t) {
    bool first = true;
    for (int j : w.order) {
      const GloveJoint& jt = g.joints[size_t(j)];
      const Eigen::Vector3d p = g.translation(t, j);
      const Eigen::Matrix3d R = g.rotation(t, j).normalized().toRotationMatrix();
      double angles[3] = {0, 0, 0};
      FT_CHECK_INPUT(rotation_to_channels(R, jt, angles), where, "frame ", t, " joint '", jt.name,
                     "': its rotation cannot be expressed with its ", jt.num_rotation_channels(),
                     " rotation channel(s)");
      if (!jt.has_position_channels()) {
        FT_CHECK_INPUT((p - jt.offset_P).cwiseAbs().maxCoeff() < 1e-9 + 1e-9 * jt.offset_P.norm(),
                       where, "frame ", t, " joint '", jt.name,
                       "': translation differs from the OFFSET but the joint has no position channels");
      }
      int r = 0;
      for (BvhChannel c : jt.channels) {
        if (!first) w.out += ' ';
        first = false;
        const double v = is_rotation(c) ? angles[r++] * core::kDegPerRad
                                        : p[channel_axis(c)] / options.metres_per_unit;
        append_fixed(w.out, v, options.decimals);
      }
      if (!jt.has_position_channels()) continue;
      // Components without a position channel come from the OFFSET; they must agree.
      for (int k = 0; k < 3; ++k) {
        bool has = false;
        for (BvhChannel c : jt.channels) has = has || (!is_rotation(c) && channel_axis(c) == k);
        FT_CHECK_INPUT(has || std::abs(p[k] - jt.offset_P[k]) < 1e-9 + 1e-9 * std::abs(jt.offset_P[k]),
                       where, "frame ", t, " joint '", jt.name, "': translation component ", k,
                       " differs from the OFFSET but has no position channel");
      }
    }
    w.out += '\n';
  }
  return w.out;
}

void write_bvh(const std::string& path, const GloveRecording& g, const BvhWriteOptions& options) {
  core::write_text_file_atomic(path, bvh_to_string(g, options, path));
}

}  // namespace fingertrack::io
