// Motion files: the layout documented in fingertrack/io/motion_file.h.
#include "fingertrack/io/motion_file.h"

#include <cmath>
#include <set>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "hdf5_util.h"

namespace fingertrack::io {
namespace {

using h5::Elem;
using Dims = std::vector<hsize_t>;

constexpr double kMaxFps = 10000.0;

}  // namespace

void validate_motion_clip(const MotionClip& c, const std::string& where) {
  FT_CHECK_INPUT(std::isfinite(c.fps) && c.fps > 0 && c.fps <= kMaxFps, where, "attribute fps: ", c.fps,
                 ", expected a rate in (0, ", kMaxFps, "] Hz");
  FT_CHECK_INPUT(c.hand == "left" || c.hand == "right", where, "attribute hand: '", c.hand,
                 "', expected 'left' or 'right'");
  FT_CHECK_INPUT(!c.joint_names.empty(), where, "attribute joint_names: empty, expected the DoF names");
  std::set<std::string> seen;
  for (const auto& n : c.joint_names) {
    FT_CHECK_INPUT(!n.empty(), where, "attribute joint_names: an empty name");
    FT_CHECK_INPUT(seen.insert(n).second, where, "attribute joint_names: '", n, "' appears twice");
  }
  FT_CHECK_INPUT(c.num_frames >= 0, where, "num_frames ", c.num_frames, " is negative");
  const size_t T = size_t(c.num_frames), J = c.joint_names.size();
  FT_CHECK_INPUT(c.angles.size() == T * J, where, "dataset /angles: ", c.angles.size(), " values, expected ", T,
                 " frames x ", J, " DoFs");
  for (size_t t = 0; t < T; ++t)
    for (size_t j = 0; j < J; ++j)
      FT_CHECK_INPUT(std::isfinite(c.angles[t * J + j]), where, "dataset /angles: frame ", t, " DoF ",
                     c.joint_names[j], " is not finite");
  if (c.time.empty()) return;
  FT_CHECK_INPUT(c.time.size() == T, where, "dataset /time: ", c.time.size(), " values, expected ", T);
  for (size_t t = 0; t < T; ++t) {
    FT_CHECK_INPUT(std::isfinite(c.time[t]), where, "dataset /time: frame ", t, " is not finite");
    FT_CHECK_INPUT(t == 0 || c.time[t] > c.time[t - 1], where, "dataset /time: frame ", t, " (", c.time[t],
                   " s) does not come after frame ", t - 1, " (", c.time[t - 1], " s)");
  }
}

MotionClip read_motion_file(const std::string& path) {
  h5::Reader r(path);
  FT_CHECK_INPUT(r.has_attribute("format") && r.attr_string("format") == kMotionFormat, path,
                 "attribute format: expected '", kMotionFormat, "' (not a fingertrack motion file)");
  const double version = r.attr_number("format_version");
  FT_CHECK_INPUT(version == kMotionFormatVersion, path, "attribute format_version: this file has version ",
                 version, ", this fingertrack reads version ", kMotionFormatVersion);
  MotionClip c;
  c.fps = r.attr_number("fps");
  c.hand = r.attr_string("hand");
  c.joint_names = r.attr_strings("joint_names");
  c.source = r.has_attribute("source") ? r.attr_string("source") : std::string();
  const Dims dt = r.array_shape("/time", Elem::kFloat64, 1);
  c.num_frames = int64_t(dt[0]);
  const Dims da = r.array_shape("/angles", Elem::kFloat32, 2);
  FT_CHECK_INPUT(da[0] == dt[0], path, "dataset /angles has ", da[0], " frames (shape ", h5::shape_string(da),
                 ") but /time has ", dt[0]);
  FT_CHECK_INPUT(da[1] == c.joint_names.size(), path, "dataset /angles has ", da[1], " DoFs (shape ",
                 h5::shape_string(da), ") but attribute joint_names lists ", c.joint_names.size(), " names");
  r.read("/time", dt, &c.time);
  r.read("/angles", da, &c.angles);
  validate_motion_clip(c, path);
  return c;
}

void write_motion_file(const std::string& path, const MotionClip& clip) {
  validate_motion_clip(clip, path);
  const hsize_t T = hsize_t(clip.num_frames), J = hsize_t(clip.num_joints());
  std::vector<double> time = clip.time;
  if (time.empty()) {
    time.resize(T);
    for (hsize_t t = 0; t < T; ++t) time[t] = double(t) / clip.fps;
  }
  core::AtomicOutput out(path);
  {
    h5::Writer w(out.temp_path(), path);
    w.attr_string("format", kMotionFormat);
    w.attr_int("format_version", kMotionFormatVersion);
    w.attr_double("fps", clip.fps);
    w.attr_string("hand", clip.hand);
    w.attr_strings("joint_names", clip.joint_names);
    w.attr_string("source", clip.source);
    w.array("/time", {T}, time.data());
    w.array("/angles", {T, J}, clip.angles.data());
    w.close();
  }
  out.commit();
}

std::vector<int> motion_joint_columns(const MotionClip& clip, const std::vector<std::string>& expected,
                                      const std::string& where) {
  std::vector<int> cols;
  cols.reserve(expected.size());
  for (const auto& n : expected) {
    int col = -1;
    for (size_t j = 0; j < clip.joint_names.size(); ++j)
      if (clip.joint_names[j] == n) col = int(j);
    FT_CHECK_INPUT(col >= 0, where, "attribute joint_names: no DoF '", n, "' of the hand model (the motion holds ",
                   clip.joint_names.size(), " DoFs of another model; retarget it with 'fingertrack motion import')");
    cols.push_back(col);
  }
  for (const auto& m : clip.joint_names) {
    bool found = false;
    for (const auto& n : expected) found = found || m == n;
    FT_CHECK_INPUT(found, where, "attribute joint_names: DoF '", m, "' is not in the hand model (", expected.size(),
                   " DoFs); retarget it with 'fingertrack motion import'");
  }
  return cols;
}

}  // namespace fingertrack::io
