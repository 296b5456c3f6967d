// BVH reader: the hierarchy is read token by token (iteratively, so a deeply nested file
// cannot exhaust the stack); the motion section line by line, one frame per line.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <string_view>
#include <unordered_set>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/rotation.h"
#include "fingertrack/core/units.h"
#include "fingertrack/io/bvh.h"
#include "marker_table_text.h"

namespace fingertrack::io {

namespace {

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; }

bool parse_double(std::string_view tok, double* v) {
  if (!tok.empty() && tok[0] == '+') tok.remove_prefix(1);
  const char* end = tok.data() + tok.size();
  const auto r = std::from_chars(tok.data(), end, *v);
  return r.ec == std::errc() && r.ptr == end;
}

class Cursor {
 public:
  Cursor(std::string_view text, std::string source) : s_(text), source_(std::move(source)) {
    if (s_.substr(0, 3) == "\xEF\xBB\xBF") pos_ = 3;  // UTF-8 byte order mark
  }
  int line() const { return line_; }
  std::string where(int line) const { return source_ + ":" + std::to_string(line); }
  [[noreturn]] void fail(int line, const std::string& msg) const { throw core::InputError(where(line), msg); }

  // Next whitespace-separated token; false at the end of the text.
  bool next(std::string_view* tok, int* tok_line) {
    while (pos_ < s_.size() && is_space(s_[pos_])) {
      if (s_[pos_] == '\n') ++line_;
      ++pos_;
    }
    if (pos_ >= s_.size()) return false;
    const size_t b = pos_;
    while (pos_ < s_.size() && !is_space(s_[pos_])) ++pos_;
    *tok = s_.substr(b, pos_ - b);
    *tok_line = line_;
    return true;
  }
  std::string_view expect(const char* what, int after_line) {
    std::string_view t;
    int l = 0;
    if (!next(&t, &l)) fail(after_line, std::string("file ends; expected ") + what);
    return t;
  }
  double number(const char* what, int after_line) {
    int l = 0;
    std::string_view t;
    if (!next(&t, &l)) fail(after_line, std::string("file ends; expected ") + what);
    double v = 0;
    if (!parse_double(t, &v))
      fail(l, "'" + std::string(t) + "' is not a number; expected " + what);
    if (!std::isfinite(v)) fail(l, std::string(what) + " is not finite");
    return v;
  }
  // The rest of the current line, trimmed; the cursor moves to the end of that line.
  std::string_view rest_of_line() {
    size_t e = pos_;
    while (e < s_.size() && s_[e] != '\n') ++e;
    std::string_view r = s_.substr(pos_, e - pos_);
    pos_ = e;
    while (!r.empty() && is_space(r.front())) r.remove_prefix(1);
    while (!r.empty() && is_space(r.back())) r.remove_suffix(1);
    return r;
  }
  // Next raw line (without its terminator); false at the end of the text.
  bool next_line(std::string_view* out, int* number) {
    if (pos_ >= s_.size()) return false;
    if (s_[pos_] == '\n') {  // finish the line the cursor stands on
      ++pos_;
      ++line_;
      if (pos_ >= s_.size()) return false;
    }
    size_t e = pos_;
    while (e < s_.size() && s_[e] != '\n') ++e;
    *out = s_.substr(pos_, e - pos_);
    *number = line_;
    pos_ = e;
    return true;
  }
  size_t remaining() const { return s_.size() - pos_; }

 private:
  std::string_view s_;
  std::string source_;
  size_t pos_ = 0;
  int line_ = 1;
};

bool parse_channel(std::string_view t, BvhChannel* c) {
  static const BvhChannel all[] = {BvhChannel::kXposition, BvhChannel::kYposition,
                                   BvhChannel::kZposition, BvhChannel::kXrotation,
                                   BvhChannel::kYrotation, BvhChannel::kZrotation};
  for (BvhChannel x : all)
    if (table::iequals(t, to_string(x))) {
      *c = x;
      return true;
    }
  return false;
}

struct Open {
  int joint;     // index, or -1 for an End Site
  int owner;     // joint owning an End Site
  int line;
  bool has_offset = false;
  bool has_channels = false;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
};

void parse_hierarchy(Cursor& c, double mpu, GloveRecording* g) {
  std::string_view tok;
  int l = 0;
  if (!c.next(&tok, &l) || tok != "HIERARCHY")
    c.fail(l ? l : 1, "expected HIERARCHY at the start of a BVH file");
  std::vector<Open> stack;
  std::unordered_set<std::string> names;
  auto open_joint = [&](int parent, int kw_line, const char* kw) {
    std::string_view name = c.rest_of_line();
    bool brace = false;
    if (!name.empty() && name.back() == '{') {
      brace = true;
      name.remove_suffix(1);
      while (!name.empty() && is_space(name.back())) name.remove_suffix(1);
    }
    if (name.empty()) c.fail(kw_line, std::string(kw) + " without a name");
    if (!names.insert(std::string(name)).second)
      c.fail(kw_line, "joint name '" + std::string(name) + "' appears twice");
    GloveJoint j;
    j.name = std::string(name);
    j.parent = parent;
    g->joints.push_back(std::move(j));
    if (!brace && c.expect("'{'", kw_line) != "{")
      c.fail(c.line(), std::string("expected '{' after ") + kw + " " + std::string(name));
    Open o;
    o.joint = g->num_joints() - 1;
    o.owner = parent;
    o.line = kw_line;
    stack.push_back(o);
  };
  for (;;) {
    if (!c.next(&tok, &l)) {
      if (stack.empty()) c.fail(c.line(), "file ends; expected MOTION after the hierarchy");
      const Open& o = stack.back();
      c.fail(c.line(), "file ends inside " +
                           (o.joint >= 0 ? "joint '" + g->joints[size_t(o.joint)].name + "'"
                                         : std::string("an End Site")) +
                           " opened at line " + std::to_string(o.line) + " (missing '}')");
    }
    if (stack.empty()) {
      if (tok == "ROOT") {
        open_joint(-1, l, "ROOT");
      } else if (tok == "MOTION") {
        break;
      } else {
        c.fail(l, "unexpected '" + std::string(tok) + "'; expected ROOT or MOTION");
      }
      continue;
    }
    Open& o = stack.back();
    if (tok == "OFFSET") {
      if (o.has_offset) c.fail(l, "second OFFSET in the same block");
      for (int k = 0; k < 3; ++k) o.offset[k] = c.number("an OFFSET value", l) * mpu;
      o.has_offset = true;
      if (o.joint >= 0) g->joints[size_t(o.joint)].offset_P = o.offset;
    } else if (tok == "}") {
      if (!o.has_offset) c.fail(l, "block opened at line " + std::to_string(o.line) + " has no OFFSET");
      if (o.joint < 0) {
        g->joints[size_t(o.owner)].end_sites_P.push_back(o.offset);
      } else if (!o.has_channels) {
        c.fail(l, "joint '" + g->joints[size_t(o.joint)].name + "' has no CHANNELS");
      }
      stack.pop_back();
    } else if (o.joint < 0) {
      c.fail(l, "unexpected '" + std::string(tok) + "' in an End Site; expected OFFSET or '}'");
    } else if (tok == "CHANNELS") {
      if (o.has_channels) c.fail(l, "second CHANNELS in joint '" + g->joints[size_t(o.joint)].name + "'");
      const double n = c.number("the channel count", l);
      if (n < 0 || n > 6 || n != std::floor(n))
        c.fail(l, "channel count " + std::to_string(n) + "; expected an integer from 0 to 6");
      GloveJoint& j = g->joints[size_t(o.joint)];
      for (int i = 0; i < int(n); ++i) {
        int cl = 0;
        std::string_view ct;
        if (!c.next(&ct, &cl)) c.fail(l, "file ends inside CHANNELS");
        BvhChannel ch;
        if (!parse_channel(ct, &ch))
          c.fail(cl, "unknown channel '" + std::string(ct) +
                         "'; expected X/Y/Zposition or X/Y/Zrotation");
        if (std::find(j.channels.begin(), j.channels.end(), ch) != j.channels.end())
          c.fail(cl, "channel " + std::string(to_string(ch)) + " listed twice for joint '" + j.name + "'");
        j.channels.push_back(ch);
      }
      o.has_channels = true;
    } else if (tok == "JOINT") {
      open_joint(o.joint, l, "JOINT");
    } else if (tok == "End") {
      const int owner = o.joint;
      std::string_view site = c.expect("'Site' after 'End'", l);
      if (site != "Site") c.fail(l, "expected 'End Site'");
      std::string_view brace = c.expect("'{'", l);
      if (brace != "{") c.fail(c.line(), "expected '{' after End Site");
      Open e;
      e.joint = -1;
      e.owner = owner;
      e.line = l;
      stack.push_back(e);
    } else {
      c.fail(l, "unexpected '" + std::string(tok) + "' in joint '" +
                    g->joints[size_t(o.joint)].name +
                    "'; expected OFFSET, CHANNELS, JOINT, End Site or '}'");
    }
  }
  if (g->joints.empty()) c.fail(l, "MOTION before any ROOT: the hierarchy is empty");
}

// One frame's channel values -> local rotations and translations.
void store_frame(const GloveRecording& g, const double* values, double mpu, double* q_out,
                 double* p_out) {
  size_t v = 0;
  for (size_t j = 0; j < g.joints.size(); ++j) {
    const GloveJoint& jt = g.joints[j];
    Eigen::Vector3d p = jt.offset_P;
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    double angles[3];
    int axes[3];
    int nrot = 0;
    for (BvhChannel ch : jt.channels) {
      const double x = values[v++];
      if (is_rotation(ch)) {
        axes[nrot] = channel_axis(ch);
        angles[nrot++] = x * core::kRadPerDeg;
      } else {
        p[channel_axis(ch)] = x * mpu;
      }
    }
    if (nrot == 3) {
      R = core::euler_to_matrix(angles, core::euler_order_from_axes(axes[0], axes[1], axes[2]));
    } else {
      for (int i = 0; i < nrot; ++i) R = R * core::axis_rotation(axes[i], angles[i]);
    }
    Eigen::Quaterniond q(R);
    q.normalize();
    if (q.w() < 0) q.coeffs() = -q.coeffs();
    q_out[j * 4 + 0] = q.w();
    q_out[j * 4 + 1] = q.x();
    q_out[j * 4 + 2] = q.y();
    q_out[j * 4 + 3] = q.z();
    for (int k = 0; k < 3; ++k) p_out[j * 3 + k] = p[k];
  }
}

}  // namespace

void BvhReadOptions::validate() const {
  FT_CHECK_INPUT(std::isfinite(metres_per_unit) && metres_per_unit > 0, "BvhReadOptions",
                 "metres_per_unit is ", metres_per_unit, "; expected a positive number");
}

GloveRecording bvh_from_string(const std::string& text, const std::string& source,
                               const BvhReadOptions& options) {
  options.validate();
  GloveRecording g;
  g.source = source;
  Cursor c(text, source);
  parse_hierarchy(c, options.metres_per_unit, &g);
  size_t nchan = 0;
  for (const GloveJoint& j : g.joints) nchan += j.channels.size();
  if (nchan == 0) c.fail(c.line(), "the hierarchy has no channels, so frames cannot hold data");

  // "Frames: N" and "Frame Time: x", with or without a space before the colon.
  auto keyword = [&](const char* word, const char* full) {
    std::string_view t = c.expect(full, c.line());
    if (t == word) {
      if (c.expect("':'", c.line()) != ":") c.fail(c.line(), std::string("expected ") + full);
    } else if (t != std::string(word) + ":") {
      c.fail(c.line(), std::string("expected ") + full + ", found '" + std::string(t) + "'");
    }
  };
  keyword("Frames", "'Frames:' after MOTION");
  const double nframes = c.number("the frame count", c.line());
  if (nframes < 0 || nframes != std::floor(nframes) || nframes > 1e9)
    c.fail(c.line(), "frame count " + std::to_string(nframes) + "; expected a whole number >= 0");
  if (c.expect("'Frame Time:'", c.line()) != "Frame")
    c.fail(c.line(), "expected 'Frame Time:' after the frame count");
  keyword("Time", "'Frame Time:'");
  g.frame_time_s = c.number("the frame time (seconds)", c.line());
  if (!(g.frame_time_s >= 1e-6 && g.frame_time_s <= 3600))
    c.fail(c.line(), "frame time " + std::to_string(g.frame_time_s) +
                         " s; expected 1e-6 to 3600 seconds");
  c.rest_of_line();

  const int64_t T = int64_t(nframes);
  const size_t J = g.joints.size();
  // Reserve no more than the remaining text could hold (2 bytes per value at least).
  const size_t cap = std::min<size_t>(size_t(T), c.remaining() / (2 * nchan) + 1);
  g.q_PJ.reserve(cap * J * 4);
  g.p_PJ.reserve(cap * J * 3);
  std::vector<double> values(nchan);
  std::string_view line;
  int ln = 0, last_line = c.line();
  int64_t t = 0;
  while (c.next_line(&line, &ln)) {
    last_line = ln;
    size_t pos = 0, n = 0;
    for (;;) {
      while (pos < line.size() && is_space(line[pos])) ++pos;
      if (pos >= line.size()) break;
      size_t e = pos;
      while (e < line.size() && !is_space(line[e])) ++e;
      const std::string_view v = line.substr(pos, e - pos);
      if (n < nchan) {
        if (t >= T) c.fail(ln, "data after the " + std::to_string(T) + " frames that 'Frames:' declares");
        double x = 0;
        if (!parse_double(v, &x))
          c.fail(ln, "frame " + std::to_string(t) + " value " + std::to_string(n + 1) + ": '" +
                         std::string(v) + "' is not a number");
        if (!std::isfinite(x))
          c.fail(ln, "frame " + std::to_string(t) + " value " + std::to_string(n + 1) +
                         " is not finite (" + std::string(v) + ")");
        values[n] = x;
      }
      ++n;
      pos = e;
    }
    if (n == 0) continue;  // blank line
    if (t >= T) c.fail(ln, "data after the " + std::to_string(T) + " frames that 'Frames:' declares");
    if (n != nchan)
      c.fail(ln, "frame " + std::to_string(t) + " has " + std::to_string(n) + " values; expected " +
                     std::to_string(nchan) + " (one per channel of the hierarchy)");
    g.q_PJ.resize(g.q_PJ.size() + J * 4);
    g.p_PJ.resize(g.p_PJ.size() + J * 3);
    store_frame(g, values.data(), options.metres_per_unit, &g.q_PJ[size_t(t) * J * 4],
                &g.p_PJ[size_t(t) * J * 3]);
    ++t;
  }
  if (t < T)
    c.fail(last_line, "file ends after " + std::to_string(t) + " of the " + std::to_string(T) +
                          " frames declared by 'Frames:' (truncated?)");
  g.time.resize(size_t(T));
  for (int64_t i = 0; i < T; ++i) g.time[size_t(i)] = double(i) * g.frame_time_s;
  return g;
}

GloveRecording read_bvh(const std::string& path, const BvhReadOptions& options) {
  return bvh_from_string(core::read_text_file(path), path, options);
}

}  // namespace fingertrack::io
