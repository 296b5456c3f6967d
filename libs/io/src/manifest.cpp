// Dataset manifests (TOML): which session belongs to which subject and split.
#include "fingertrack/io/manifest.h"

#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>
#include <map>
#include <set>
#include <sstream>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/io/session.h"
#include "fingertrack/core/toml_reader.h"

namespace fs = std::filesystem;

namespace fingertrack::io {
namespace {

using core::detail::concat;

const char* const kSplits[] = {"train", "val", "test"};

bool known_split(const std::string& s) {
  for (const char* k : kSplits)
    if (s == k) return true;
  return false;
}

std::string at_line(const std::string& file, const toml::node& node) { return core::toml_where(file, &node); }

std::string manifest_file_of(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return (fs::path(path) / "manifest.toml").string();
  return path;
}

std::string resolve(const std::string& manifest_file, const std::string& file) {
  const fs::path f(file);
  if (f.is_absolute()) return f.lexically_normal().string();
  return (fs::path(manifest_file).parent_path() / f).lexically_normal().string();
}

std::string required_string(const toml::table& t, const char* key, const std::string& file,
                            const std::string& where) {
  const toml::node* n = t.get(key);
  FT_CHECK_INPUT(n != nullptr, where, "session entry has no '", key, "'");
  const auto* s = n->as_string();
  FT_CHECK_INPUT(s != nullptr, at_line(file, *n), "'", key, "' must be a string");
  FT_CHECK_INPUT(!s->get().empty(), at_line(file, *n), "'", key, "' is empty");
  return s->get();
}

// [start_s, end_s) with NaN as -inf / +inf.
bool ranges_overlap(const ManifestEntry& a, const ManifestEntry& b) {
  const double inf = std::numeric_limits<double>::infinity();
  const double a0 = std::isnan(a.start_s) ? -inf : a.start_s, a1 = std::isnan(a.end_s) ? inf : a.end_s;
  const double b0 = std::isnan(b.start_s) ? -inf : b.start_s, b1 = std::isnan(b.end_s) ? inf : b.end_s;
  return a0 < b1 && b0 < a1;
}

std::string range_text(const ManifestEntry& e) {
  return concat("[", std::isnan(e.start_s) ? std::string("start") : concat(e.start_s), ", ",
                std::isnan(e.end_s) ? std::string("end") : concat(e.end_s), ") s");
}

double optional_seconds(const toml::table& t, const char* key, const std::string& file) {
  const toml::node* n = t.get(key);
  if (n == nullptr) return std::numeric_limits<double>::quiet_NaN();
  const std::optional<double> v = n->value<double>();  // integers too
  FT_CHECK_INPUT(v.has_value() && std::isfinite(*v), at_line(file, *n), "'", key, "' must be a number of seconds");
  return *v;
}

// The rules shared by reading and writing: known splits, ordered time ranges, a file in
// several entries only with disjoint ranges, no subject in both train and test unless
// allowed. `where(i)` names entry i in messages.
template <typename Where>
void check_entries(const Manifest& m, Where where) {
  std::map<std::string, std::vector<size_t>> entries_of_file;
  std::map<std::string, std::set<std::string>> splits_of_subject;
  for (size_t i = 0; i < m.sessions.size(); ++i) {
    const ManifestEntry& e = m.sessions[i];
    FT_CHECK_INPUT(!e.file.empty(), where(i), "session entry has an empty 'file'");
    FT_CHECK_INPUT(!e.subject.empty(), where(i), "session '", e.file, "' has an empty 'subject'");
    FT_CHECK_INPUT(known_split(e.split), where(i), "session '", e.file, "': split '", e.split,
                   "' is not one of train, val, test");
    FT_CHECK_INPUT(!std::isinf(e.start_s) && !std::isinf(e.end_s), where(i), "session '", e.file,
                   "': start_s / end_s must be finite seconds (leave one out for an open range)");
    FT_CHECK_INPUT(std::isnan(e.start_s) || std::isnan(e.end_s) || e.start_s < e.end_s, where(i), "session '",
                   e.file, "': start_s = ", e.start_s, " is not before end_s = ", e.end_s);
    for (size_t j : entries_of_file[e.path]) {
      const ManifestEntry& o = m.sessions[j];
      if (!ranges_overlap(o, e)) continue;
      if (!o.has_range() && !e.has_range())
        throw core::InputError(where(i), concat("session file '", e.file, "' is listed twice (also entry ", j + 1,
                                          "); a file belongs to exactly one split unless its entries hold "
                                          "disjoint time ranges (start_s / end_s)"));
      throw core::InputError(where(i), concat("session file '", e.file, "' is listed twice (also entry ", j + 1,
                                        ") with overlapping time ranges ", range_text(o), " (", o.split, ") and ",
                                        range_text(e), " (", e.split, "): the same frames would be used twice"));
    }
    entries_of_file[e.path].push_back(i);
    splits_of_subject[e.subject].insert(e.split);
  }
  if (m.allow_subject_overlap) return;
  for (const auto& [subject, splits] : splits_of_subject) {
    FT_CHECK_INPUT(!(splits.count("train") && splits.count("test")), m.path, "subject '", subject,
                   "' has sessions in both train and test, which leaks the subject into the "
                   "test score; set allow_subject_overlap = true if that is intended");
  }
}

void check_exists(const Manifest& m, const ManifestEntry& e) {
  FT_CHECK_INPUT(core::path_exists(e.path), m.path, "session file '", e.file, "' (subject ", e.subject, ", split ",
                 e.split, ") does not exist: ", e.path);
}

// A TOML float (always with a point) that reads back to the same double, in the fewest
// digits that do (2.4, not 2.3999999999999999).
std::string seconds_text(double v) {
  std::string t;
  for (int digits = 15; digits <= 17; ++digits) {
    std::ostringstream os;
    os.precision(digits);
    os << v;
    t = os.str();
    if (std::stod(t) == v) break;
  }
  if (t.find_first_of(".eE") == std::string::npos) t += ".0";
  return t;
}

}  // namespace

std::string ManifestEntry::label() const {
  if (!has_range()) return file;
  return concat(file, " ", range_text(*this));
}

Session read_entry_session(const ManifestEntry& e, const SessionReadOptions& options) {
  Session s = read_session(e.path, options);
  if (!e.has_range()) return s;
  const int64_t T = s.num_frames;
  const double t0 = s.time.empty() ? 0.0 : s.time.front(), t1 = s.time.empty() ? 0.0 : s.time.back();
  s = slice_session_time(s, e.start_s, e.end_s);
  FT_CHECK_INPUT(s.num_frames > 0 || !options.markers, e.path, "the manifest entry's time range ", range_text(e),
                 " holds no frame of the session (", T, " frames, ", t0, " to ", t1, " s)");
  s.session += concat("@", std::isnan(e.start_s) ? std::string() : concat(e.start_s), "-",
                      std::isnan(e.end_s) ? std::string() : concat(e.end_s), "s");
  return s;
}

std::vector<const ManifestEntry*> Manifest::split(const std::string& which) const {
  std::vector<const ManifestEntry*> out;
  for (const auto& e : sessions)
    if (e.split == which) out.push_back(&e);
  return out;
}

Manifest read_manifest(const std::string& path) {
  const std::string file = manifest_file_of(path);
  FT_CHECK_INPUT(core::path_exists(file), file, "manifest not found");
  const toml::table root = core::parse_toml_file(file);
  Manifest m;
  m.path = file;
  m.name = fs::path(file).parent_path().filename().string();
  bool have_sessions = false;
  for (const auto& [key, node] : root) {
    const std::string k(key.str());
    if (k == "name") {
      const auto* s = node.as_string();
      FT_CHECK_INPUT(s != nullptr, at_line(file, node), "'name' must be a string");
      m.name = s->get();
    } else if (k == "allow_subject_overlap") {
      const auto* b = node.as_boolean();
      FT_CHECK_INPUT(b != nullptr, at_line(file, node), "'allow_subject_overlap' must be true or false");
      m.allow_subject_overlap = b->get();
    } else if (k == "sessions") {
      const auto* arr = node.as_array();
      FT_CHECK_INPUT(arr != nullptr && arr->is_array_of_tables(), at_line(file, node),
                     "'sessions' must be an array of tables ([[sessions]] blocks)");
      have_sessions = true;
      for (const auto& item : *arr) {
        const toml::table& t = *item.as_table();
        const std::string where = at_line(file, item);
        for (const auto& [ek, ev] : t) {
          const std::string ks(ek.str());
          FT_CHECK_INPUT(ks == "file" || ks == "subject" || ks == "split" || ks == "start_s" || ks == "end_s",
                         at_line(file, ev), "unknown key '", ks,
                         "' in [[sessions]] (known: file, subject, split, start_s, end_s)");
        }
        ManifestEntry e;
        e.file = required_string(t, "file", file, where);
        e.subject = required_string(t, "subject", file, where);
        e.split = required_string(t, "split", file, where);
        e.start_s = optional_seconds(t, "start_s", file);
        e.end_s = optional_seconds(t, "end_s", file);
        e.path = resolve(file, e.file);
        m.sessions.push_back(std::move(e));
      }
    } else {
      throw core::InputError(at_line(file, node), "unknown key '" + k +
                                                "' (known: name, allow_subject_overlap, sessions)");
    }
  }
  FT_CHECK_INPUT(have_sessions && !m.sessions.empty(), file, "no [[sessions]] entries");
  // Entry lines for messages: the array's items keep their source positions.
  std::vector<std::string> where;
  for (const auto& item : *root["sessions"].as_array()) where.push_back(at_line(file, item));
  check_entries(m, [&](size_t i) { return where[i]; });
  return m;
}

void write_manifest(const std::string& path, const Manifest& manifest) {
  const std::string file = manifest_file_of(path);
  Manifest m = manifest;
  m.path = file;
  for (auto& e : m.sessions) {
    if (e.file.empty() && !e.path.empty())
      e.file = fs::path(e.path).lexically_relative(fs::path(file).parent_path()).string();
    e.path = resolve(file, e.file);
  }
  FT_CHECK_INPUT(!m.sessions.empty(), file, "a manifest needs at least one session");
  check_entries(m, [&](size_t i) { return concat(file, " (session entry ", i + 1, ")"); });

  std::ostringstream os;
  os << "# fingertrack dataset manifest: session files (relative to this folder), subjects, splits.\n";
  os << "name = " << core::toml_quote(m.name, true) << "\n";
  os << "allow_subject_overlap = " << (m.allow_subject_overlap ? "true" : "false") << "\n";
  for (const auto& e : m.sessions) {
    os << "\n[[sessions]]\n";
    os << "file = " << core::toml_quote(e.file, true) << "\n";
    os << "subject = " << core::toml_quote(e.subject, true) << "\n";
    os << "split = " << core::toml_quote(e.split, true) << "\n";
    if (!std::isnan(e.start_s)) os << "start_s = " << seconds_text(e.start_s) << "\n";
    if (!std::isnan(e.end_s)) os << "end_s = " << seconds_text(e.end_s) << "\n";
  }
  core::write_text_file_atomic(file, os.str());
}

std::string first_name_difference(const std::vector<std::string>& a, const std::vector<std::string>& b) {
  if (a.size() != b.size()) return concat(b.size(), " names instead of ", a.size());
  for (size_t i = 0; i < a.size(); ++i)
    if (a[i] != b[i]) return concat("name ", i, " is '", b[i], "' instead of '", a[i], "'");
  return {};
}

void check_same_layout(const Session& first, const std::string& first_label, const Session& s,
                       const std::string& label, const std::string& where) {
  const std::string dm = first_name_difference(first.marker_names, s.marker_names);
  FT_CHECK_INPUT(dm.empty(), where, "session '", label, "' has another marker layout than '", first_label,
                 "': attribute marker_names has ", dm);
  const std::string dj = first_name_difference(first.joint_names, s.joint_names);
  FT_CHECK_INPUT(dj.empty(), where, "session '", label, "' has another joint layout than '", first_label,
                 "': attribute joint_names has ", dj);
}

void check_manifest_sessions(const Manifest& manifest) {
  Session first;
  for (const auto& e : manifest.sessions) {
    check_exists(manifest, e);
    Session info = read_session_info(e.path);
    FT_CHECK_INPUT(info.subject == e.subject, manifest.path, "session '", e.file,
                   "': the manifest says subject '", e.subject, "' but the file says '",
                   info.subject, "'");
    if (&e == &manifest.sessions.front())
      first = std::move(info);
    else
      check_same_layout(first, manifest.sessions.front().file, info, e.file, manifest.path);
  }
}

void for_each_session(const Manifest& manifest, const std::string& split, const SessionVisitor& fn,
                      const SessionVisitOptions& options) {
  const std::vector<const ManifestEntry*> entries = manifest.split(split);
  if (entries.empty()) return;
  // The reference is the manifest's first entry, whatever the split: one layout per dataset.
  const ManifestEntry& ref = manifest.sessions.front();
  check_exists(manifest, ref);
  const Session first = read_session_info(ref.path);
  for (const ManifestEntry* e : entries) {
    check_exists(manifest, *e);
    const Session s = options.attributes_only ? read_session_info(e->path) : read_entry_session(*e, options.read);
    check_same_layout(first, ref.file, s, e->file, manifest.path);
    fn(*e, s);
  }
}

}  // namespace fingertrack::io
