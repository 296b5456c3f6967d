// `fingertrack inspect` descriptions (describe.h).
#include "fingertrack/io/describe.h"

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <vector>

#include "fingertrack/core/error.h"
#include "fingertrack/core/progress.h"
#include "fingertrack/core/units.h"
#include "fingertrack/io/manifest.h"
#include "fingertrack/io/marker_stream.h"
#include "fingertrack/io/marker_table.h"
#include "fingertrack/io/session.h"
#include "fingertrack/io/session_stats.h"
#include "fingertrack/core/toml_reader.h"

namespace fs = std::filesystem;

namespace fingertrack::io {
namespace {

std::string fmt(const char* f, ...) __attribute__((format(printf, 1, 2)));
std::string fmt(const char* f, ...) {
  char buf[1024];
  va_list ap;
  va_start(ap, f);
  std::vsnprintf(buf, sizeof buf, f, ap);
  va_end(ap);
  return buf;
}

std::string human_bytes(uintmax_t n) {
  if (n < 1024) return fmt("%ju B", n);
  if (n < 1024 * 1024) return fmt("%.1f KiB", double(n) / 1024.0);
  if (n < uintmax_t(1024) * 1024 * 1024) return fmt("%.1f MiB", double(n) / (1024.0 * 1024.0));
  return fmt("%.2f GiB", double(n) / (1024.0 * 1024.0 * 1024.0));
}

uintmax_t file_bytes(const std::string& path) {
  std::error_code ec;
  const uintmax_t n = fs::file_size(path, ec);
  return ec ? 0 : n;
}

std::string join(const std::vector<std::string>& v, const char* sep = ", ") {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? sep : "") + v[i];
  return s;
}

// "key              value" lines.
class Lines {
 public:
  explicit Lines(std::ostream& out) : out_(out) {}
  void operator()(const char* key, const std::string& value) { out_ << fmt("%-16s ", key) << value << '\n'; }
  std::ostream& raw() { return out_; }

 private:
  std::ostream& out_;
};

double duration_s(const Session& s) { return double(s.num_frames) / s.fps; }

// The `name = "..."` of the hand model config's [model] table, if it has one. A light scan
// instead of HandModel::parse: inspect describes a file even when its model text is broken.
std::string hand_model_name(const std::string& text) {
  std::istringstream is(text);
  std::string l;
  bool in_model = true;  // top level, until a table header says otherwise
  while (std::getline(is, l)) {
    const size_t k = l.find_first_not_of(" \t");
    if (k == std::string::npos || l[k] == '#') continue;
    if (l[k] == '[') {
      in_model = l.compare(k, 7, "[model]") == 0;
      continue;
    }
    if (!in_model || l.compare(k, 4, "name") != 0) continue;
    const size_t eq = l.find_first_not_of(" \t", k + 4);
    if (eq == std::string::npos || l[eq] != '=') continue;  // "names", "name_x", ...
    const size_t q1 = l.find('"', eq), q2 = q1 == std::string::npos ? q1 : l.find('"', q1 + 1);
    if (q2 != std::string::npos) return l.substr(q1 + 1, q2 - q1 - 1);
  }
  return {};
}

void print_occlusions(const Session& s, const OcclusionStats& st, Lines& line) {
  line("markers", fmt("%d, %.2f %% of marker-frames missing", s.num_markers(), st.missing_percent));
  if (s.num_markers() > 0) {
    line.raw() << fmt("  %-20s %10s %11s %10s\n", "marker", "missing %", "occlusions", "longest s");
    for (const auto& m : st.markers)
      line.raw() << fmt("  %-20s %10.2f %11lld %10.3f\n", m.name.c_str(), m.missing_percent,
                        (long long)m.num_events, m.longest_s);
  }
  const DurationSummary& d = st.durations;
  if (d.count == 0) {
    line("occlusions", "none");
  } else {
    int64_t censored = 0;
    for (const auto& e : st.events) censored += e.censored ? 1 : 0;
    line("occlusions", fmt("%lld events (%lld touch the start or end)", (long long)d.count,
                           (long long)censored));
    line("  duration", fmt("p50 %.3f s, p90 %.3f s, p99 %.3f s, mean %.3f s, max %.3f s", d.p50_s,
                           d.p90_s, d.p99_s, d.mean_s, d.max_s));
    line("  short", fmt("%.1f %% shorter than %.2f s", 100.0 * d.short_fraction, d.short_threshold_s));
  }
  if (s.num_frames > 0) {
    std::string h;
    size_t last = 0;
    for (size_t k = 0; k < st.occluded_at_once.size(); ++k)
      if (st.occluded_at_once[k] > 0) last = k;
    for (size_t k = 0; k <= last; ++k) {
      h += fmt("%s%zu: %.1f %%", k ? ", " : "", k,
               100.0 * double(st.occluded_at_once[k]) / double(s.num_frames));
    }
    line("hidden at once", h + " of frames");
    line("fully visible", fmt("%lld frames (%.1f %%)", (long long)st.fully_visible_frames,
                              st.fully_visible_percent));
  }
}

void print_fused(const Session& s, Lines& line) {
  int64_t valid = 0;
  std::vector<double> marker_mm, glove_deg;
  for (int64_t t = 0; t < s.num_frames; ++t) {
    if (!s.fused_valid[t]) continue;
    ++valid;
    marker_mm.push_back(double(s.fused_residual[t * 2]) * core::kMmPerM);
    glove_deg.push_back(double(s.fused_residual[t * 2 + 1]) * core::kDegPerRad);
  }
  std::string v = fmt("valid %.1f %% (%lld / %lld frames)", 100.0 * double(valid) / double(s.num_frames),
                      (long long)valid, (long long)s.num_frames);
  if (valid > 0)
    v += fmt("; median residual %.2f mm (markers), %.2f deg (glove)", percentile(marker_mm, 50),
             percentile(glove_deg, 50));
  line("fused", v);
}

struct Totals {
  int64_t sessions = 0, frames = 0, marker_frames = 0, missing = 0;
  double seconds = 0.0;
  uintmax_t bytes = 0;
  std::vector<double> durations;  // occlusion durations, for the dataset percentiles
  void add(const Session& s, const OcclusionStats& st, uintmax_t b) {
    ++sessions;
    frames += s.num_frames;
    seconds += duration_s(s);
    marker_frames += s.num_frames * s.num_markers();
    missing += st.missing_marker_frames;
    bytes += b;
    durations.insert(durations.end(), st.event_durations_s.begin(), st.event_durations_s.end());
  }
  std::string describe() const {
    return fmt("%lld sessions, %lld frames, %s, %.2f %% missing, %s", (long long)sessions,
               (long long)frames, core::Progress::format_duration(seconds).c_str(),
               marker_frames ? 100.0 * double(missing) / double(marker_frames) : 0.0,
               human_bytes(bytes).c_str());
  }
};

// A hand model config has these tables; a manifest none of them.
bool looks_like_hand_model(const std::string& path) {
  const toml::table t = core::parse_toml_file(path);
  for (const char* key : {"model", "bone", "marker", "sensor"})
    if (t.contains(key)) return true;
  return false;
}

}  // namespace

void DescribeOptions::validate() const {
  FT_CHECK_INPUT(!path.empty(), "inspect", "no file given");
  FT_CHECK_INPUT(std::isfinite(short_threshold_s) && short_threshold_s > 0, "inspect", "--short is ",
                 short_threshold_s, ", expected a duration > 0 in seconds");
}

void describe_session(const std::string& path, const DescribeOptions& opt, std::ostream& out) {
  const Session s = read_session(path);
  Lines line(out);
  line("file", fmt("%s (%s)", path.c_str(), human_bytes(file_bytes(path)).c_str()));
  line("format version", std::to_string(s.format_version));
  line("subject", s.subject);
  line("session", s.session);
  line("hand", s.hand);
  line("source", to_string(s.source));
  line("created by", s.created_by.empty() ? "(not recorded)" : s.created_by);
  const std::string model = hand_model_name(s.hand_model);
  line("hand model", s.hand_model.empty() ? "(not recorded)"
                                          : fmt("%s (%zu bytes of config)",
                                                model.empty() ? "unnamed" : model.c_str(),
                                                s.hand_model.size()));
  line("frames", std::to_string(s.num_frames));
  std::string dur = fmt("%.2f s (%s) at %g fps", duration_s(s),
                        core::Progress::format_duration(duration_s(s)).c_str(), s.fps);
  if (s.num_frames > 0) dur += fmt(", time %.3f .. %.3f s", s.time.front(), s.time.back());
  line("duration", dur);
  line("calibration pose", s.has_calibration_pose()
                               ? fmt("%.3f .. %.3f s (the hand model's rest pose held)",
                                     s.calibration_pose_begin_s, s.calibration_pose_end_s)
                               : std::string("none declared"));
  std::vector<std::string> groups = {"markers"};
  if (s.num_sensors() > 0) groups.push_back("imu");
  if (s.has_truth()) groups.push_back("truth");
  if (s.has_fused()) groups.push_back("fused");
  if (s.has_pred()) groups.push_back("pred");
  line("groups", join(groups, " "));

  OcclusionStatsOptions so;
  so.short_threshold_s = opt.short_threshold_s;
  print_occlusions(s, compute_occlusion_stats(s, so), line);
  line("glove sensors", s.num_sensors() == 0 ? std::string("none")
                                             : fmt("%d: %s", s.num_sensors(), join(s.sensor_names).c_str()));
  line("joints", s.num_joints() == 0 ? std::string("none")
                                     : fmt("%d (%s .. %s)", s.num_joints(), s.joint_names.front().c_str(),
                                           s.joint_names.back().c_str()));
  if (s.has_fused() && s.num_frames > 0) print_fused(s, line);
  if (s.has_pred() && s.num_frames * s.num_markers() > 0) {
    int64_t filled = 0;
    for (uint8_t f : s.pred_filled) filled += f;
    line("pred", fmt("%.2f %% of marker-frames filled by the predictor%s",
                     100.0 * double(filled) / double(s.pred_filled.size()),
                     s.pred_angles.empty() ? "; no angles (a marker-only model)" : ""));
  }
}

void describe_recording(const std::string& path, const DescribeOptions& opt, std::ostream& out) {
  // As a session (markers only) for the occlusion statistics sessions get.
  const Session s = recording_session(read_marker_file(path, opt.file), fs::path(path).stem().string());
  Lines line(out);
  line("file", fmt("%s (%s), a marker recording", path.c_str(), human_bytes(file_bytes(path)).c_str()));
  line("frames", std::to_string(s.num_frames));
  std::string dur = fmt("%.2f s (%s) at %g Hz", duration_s(s), core::Progress::format_duration(duration_s(s)).c_str(),
                        s.fps);
  if (s.num_frames > 0) dur += fmt(", time %.3f .. %.3f s", s.time.front(), s.time.back());
  line("duration", dur);
  OcclusionStatsOptions so;
  so.short_threshold_s = opt.short_threshold_s;
  print_occlusions(s, compute_occlusion_stats(s, so), line);
  line("use", "track --in, fuse --markers, model fit --markers, a recipe's markers = (names other than the hand "
              "model's: a mapping, --map)");
}

void describe_manifest(const std::string& path, const DescribeOptions& opt, std::ostream& out) {
  const Manifest m = read_manifest(path);
  Lines line(out);
  line("manifest", fmt("%s (name \"%s\")", m.path.c_str(), m.name.c_str()));
  line("sessions", std::to_string(m.sessions.size()));
  out << fmt("\n%-6s %-10s %-28s %9s %10s %10s %11s\n", "split", "subject", "file", "frames", "duration",
             "missing %", "size");
  std::map<std::string, Totals> by_split;
  Totals all;
  int failed = 0;
  OcclusionStatsOptions so;
  so.short_threshold_s = opt.short_threshold_s;
  so.keep_events = false;
  SessionReadOptions ro;
  ro.imu = ro.truth = ro.fused = ro.pred = false;
  std::set<std::string> counted;
  for (const auto& e : m.sessions) {
    try {
      const Session s = read_entry_session(e, ro);
      const OcclusionStats st = compute_occlusion_stats(s, so);
      // A file listed with several time ranges counts its bytes once.
      const uintmax_t b = counted.insert(e.path).second ? file_bytes(e.path) : 0;
      out << fmt("%-6s %-10s %-28s %9lld %10s %10.2f %11s\n", e.split.c_str(), e.subject.c_str(),
                 e.label().c_str(), (long long)s.num_frames, core::Progress::format_duration(duration_s(s)).c_str(),
                 st.missing_percent, human_bytes(b).c_str());
      by_split[e.split].add(s, st, b);
      all.add(s, st, b);
    } catch (const core::InputError& err) {
      ++failed;
      out << fmt("%-6s %-10s %-28s ERROR ", e.split.c_str(), e.subject.c_str(), e.label().c_str())
          << core::one_line_message(err.what()) << '\n';
    }
  }
  out << '\n';
  for (const char* split : {"train", "val", "test"}) {
    const auto it = by_split.find(split);
    if (it != by_split.end()) line(split, it->second.describe());
  }
  line("all", all.describe());
  const DurationSummary d = summarize_durations(all.durations, opt.short_threshold_s);
  if (d.count > 0) {
    line("occlusions", fmt("%lld events, p50 %.3f s, p90 %.3f s, p99 %.3f s, %.1f %% shorter than %.2f s",
                           (long long)d.count, d.p50_s, d.p90_s, d.p99_s, 100.0 * d.short_fraction,
                           d.short_threshold_s));
  }
  out.flush();
  FT_CHECK_INPUT(failed == 0, m.path, failed, " of ", m.sessions.size(), " sessions could not be read");
  check_manifest_sessions(m);
  line("layout", "all sessions share one marker and joint layout");
}

void describe_path(const DescribeOptions& opt, std::ostream& out) {
  opt.validate();
  std::error_code ec;
  const bool is_dir = fs::is_directory(opt.path, ec);
  if (is_dir) {
    FT_CHECK_INPUT(fs::exists(fs::path(opt.path) / "manifest.toml"), opt.path,
                   "is a folder without a manifest.toml; give a session .h5 file, a manifest or a "
                   "dataset folder");
    describe_manifest(opt.path, opt, out);
  } else if (is_marker_recording_path(opt.path)) {
    describe_recording(opt.path, opt, out);
  } else if (fs::path(opt.path).extension() == ".toml") {
    FT_CHECK_INPUT(!looks_like_hand_model(opt.path), opt.path,
                   "this is a hand model, not a dataset manifest; use `fingertrack model check` to check it");
    describe_manifest(opt.path, opt, out);
  } else {
    describe_session(opt.path, opt, out);
  }
  out.flush();
}

}  // namespace fingertrack::io
