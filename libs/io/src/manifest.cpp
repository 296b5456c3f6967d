// Dataset manifests (TOML): which session belongs to which subject and split.
#include "fingertrack/io/manifest.h"

#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/io/session.h"
#include "fingertrack/io/toml_reader.h"

namespace fs = std::filesystem;

namespace fingertrack {
namespace {

using detail::concat;

const char* const kSplits[] = {"train", "val", "test"};

bool known_split(const std::string& s) {
  for (const char* k : kSplits)
    if (s == k) return true;
  return false;
}

std::string at_line(const std::string& file, const toml::node& node) { return toml_where(file, &node); }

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

// The rules shared by reading and writing: known splits, one entry per file, no subject
// in both train and test unless allowed. `where(i)` names entry i in messages.
template <typename Where>
void check_entries(const Manifest& m, Where where) {
  std::map<std::string, size_t> seen_file;
  std::map<std::string, std::set<std::string>> splits_of_subject;
  for (size_t i = 0; i < m.sessions.size(); ++i) {
    const ManifestEntry& e = m.sessions[i];
    FT_CHECK_INPUT(!e.file.empty(), where(i), "session entry has an empty 'file'");
    FT_CHECK_INPUT(!e.subject.empty(), where(i), "session '", e.file, "' has an empty 'subject'");
    FT_CHECK_INPUT(known_split(e.split), where(i), "session '", e.file, "': split '", e.split,
                   "' is not one of train, val, test");
    const auto [it, fresh] = seen_file.emplace(e.path, i);
    FT_CHECK_INPUT(fresh, where(i), "session file '", e.file, "' is listed twice (also entry ",
                   it->second + 1, "); a file belongs to exactly one split");
    splits_of_subject[e.subject].insert(e.split);
  }
  if (m.allow_subject_overlap) return;
  for (const auto& [subject, splits] : splits_of_subject) {
    FT_CHECK_INPUT(!(splits.count("train") && splits.count("test")), m.path, "subject '", subject,
                   "' has sessions in both train and test, which leaks the subject into the "
                   "test score; set allow_subject_overlap = true if that is intended");
  }
}

std::string first_difference(const std::vector<std::string>& a, const std::vector<std::string>& b) {
  if (a.size() != b.size()) return concat(b.size(), " names instead of ", a.size());
  for (size_t i = 0; i < a.size(); ++i)
    if (a[i] != b[i]) return concat("name ", i, " is '", b[i], "' instead of '", a[i], "'");
  return {};
}

std::string toml_quote(const std::string& s) {
  std::ostringstream os;
  os << toml::value<std::string>(s);
  return os.str();
}

}  // namespace

std::vector<const ManifestEntry*> Manifest::split(const std::string& which) const {
  std::vector<const ManifestEntry*> out;
  for (const auto& e : sessions)
    if (e.split == which) out.push_back(&e);
  return out;
}

Manifest read_manifest(const std::string& path) {
  const std::string file = manifest_file_of(path);
  FT_CHECK_INPUT(path_exists(file), file, "manifest not found");
  const toml::table root = parse_toml_file(file);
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
          FT_CHECK_INPUT(ks == "file" || ks == "subject" || ks == "split", at_line(file, ev),
                         "unknown key '", ks, "' in [[sessions]] (known: file, subject, split)");
        }
        ManifestEntry e;
        e.file = required_string(t, "file", file, where);
        e.subject = required_string(t, "subject", file, where);
        e.split = required_string(t, "split", file, where);
        e.path = resolve(file, e.file);
        m.sessions.push_back(std::move(e));
      }
    } else {
      throw InputError(at_line(file, node), "unknown key '" + k +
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
  os << "name = " << toml_quote(m.name) << "\n";
  os << "allow_subject_overlap = " << (m.allow_subject_overlap ? "true" : "false") << "\n";
  for (const auto& e : m.sessions) {
    os << "\n[[sessions]]\n";
    os << "file = " << toml_quote(e.file) << "\n";
    os << "subject = " << toml_quote(e.subject) << "\n";
    os << "split = " << toml_quote(e.split) << "\n";
  }
  write_text_file_atomic(file, os.str());
}

void check_manifest_sessions(const Manifest& manifest) {
  const Session* first = nullptr;
  std::string first_file;
  Session first_info;
  for (const auto& e : manifest.sessions) {
    FT_CHECK_INPUT(path_exists(e.path), manifest.path, "session file '", e.file, "' (", e.path,
                   ") does not exist");
    Session info = read_session_info(e.path);
    FT_CHECK_INPUT(info.subject == e.subject, manifest.path, "session '", e.file,
                   "': the manifest says subject '", e.subject, "' but the file says '",
                   info.subject, "'");
    if (!first) {
      first_info = std::move(info);
      first = &first_info;
      first_file = e.file;
      continue;
    }
    const std::string dm = first_difference(first->marker_names, info.marker_names);
    FT_CHECK_INPUT(dm.empty(), manifest.path, "session '", e.file, "' has another marker layout than '",
                   first_file, "': attribute marker_names has ", dm);
    const std::string dj = first_difference(first->joint_names, info.joint_names);
    FT_CHECK_INPUT(dj.empty(), manifest.path, "session '", e.file, "' has another joint layout than '",
                   first_file, "': attribute joint_names has ", dj);
  }
}

}  // namespace fingertrack
