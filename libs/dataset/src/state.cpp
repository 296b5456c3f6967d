#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/hash.h"
#include "fingertrack/core/job_runner.h"
#include "fingertrack/dataset/build.h"
#include "fingertrack/core/toml_reader.h"
#include "internal.h"

namespace fingertrack::dataset {

namespace {

std::string hex(uint64_t h) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

}  // namespace

std::string text_hash(const std::string& text) {
  return hex(core::fnv1a64(text));
}

std::string file_hash(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  FT_CHECK_INPUT(in, path, "cannot be read");
  uint64_t h = core::kFnv1aOffset;
  std::vector<char> buf(1 << 16);
  while (in) {
    in.read(buf.data(), std::streamsize(buf.size()));
    const std::streamsize n = in.gcount();
    h = core::fnv1a64_bytes(buf.data(), size_t(n), h);
  }
  FT_CHECK_INPUT(in.eof(), path, "read failed");
  return hex(h);
}

namespace detail {

namespace fs = std::filesystem;

std::string state_dir(const std::string& out_dir) { return (fs::path(out_dir) / ".build" / "takes").string(); }
std::string state_path(const std::string& out_dir, const std::string& take) {
  return (fs::path(state_dir(out_dir)) / (take + ".toml")).string();
}
std::string session_rel(const std::string& take) { return "sessions/" + take + ".h5"; }

void write_state(const std::string& path, const TakeState& s) {
  std::ostringstream o;
  o.precision(17);
  o << "# Written by `fingertrack dataset build`: what made this take's session.\n";
  o << "take = " << core::toml_quote(s.take) << "\nkey = " << core::toml_quote(s.key) << "\nsubject = " << core::toml_quote(s.subject)
    << "\nsplit = " << core::toml_quote(s.split) << "\nsession = " << core::toml_quote(s.session) << "\nsession_hash = " << core::toml_quote(s.session_hash)
    << "\nsource = " << core::toml_quote(s.source) << "\nsource_hash = " << core::toml_quote(s.source_hash) << "\n";
  if (!std::isnan(s.range_begin_s)) o << "range_begin_s = " << s.range_begin_s << "\nrange_end_s = " << s.range_end_s << "\n";
  o << "frames = " << s.frames << "\nvalid_frames = " << s.valid_frames << "\nseconds = " << s.seconds << "\n";
  core::write_text_file_atomic(path, o.str());
}

TakeState load_state(const std::string& path) {
  const toml::table t = core::parse_toml_file(path);
  core::TomlReader r(t, path, "");
  TakeState s;
  s.take = r.get_string("take", "");
  s.key = r.get_string("key", "");
  s.subject = r.get_string("subject", "");
  s.split = r.get_string("split", "");
  s.session = r.get_string("session", "");
  s.session_hash = r.get_string("session_hash", "");
  s.source = r.get_string("source", "");
  s.source_hash = r.get_string("source_hash", "");
  s.range_begin_s = r.get_double("range_begin_s", kNaN);
  s.range_end_s = r.get_double("range_end_s", kNaN);
  s.frames = r.get_int("frames", 0);
  s.valid_frames = r.get_int("valid_frames", 0);
  s.seconds = r.get_double("seconds", 0.0);
  r.finish();
  FT_CHECK_INPUT(!s.take.empty() && !s.key.empty() && !s.session.empty(), path, "a build state needs take, key and session");
  return s;
}

bool read_state(const std::string& path, TakeState* state) {
  if (!core::path_exists(path)) return false;
  *state = load_state(path);
  return true;
}

void parallel_for(int n, int jobs, const std::function<void(int)>& fn) {
  core::JobOptions jo;
  jo.threads = jobs;  // 0 = hardware threads
  core::run_jobs(n, jo, [&](int64_t i, core::JobContext&) { fn(int(i)); });
}

}  // namespace detail
}  // namespace fingertrack::dataset
