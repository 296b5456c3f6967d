#include "fingertrack/io/mapping.h"

#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/log.h"
#include "fingertrack/core/strings.h"
#include "fingertrack/core/toml_reader.h"

namespace fingertrack::io {

namespace {

std::string at_line(const std::string& source, const toml::node& n) { return core::toml_where(source, &n); }

NameMapping parse_section(const toml::table& t, const std::string& section, const std::string& source) {
  NameMapping m;
  m.present = true;
  std::set<std::string> seen;
  for (const auto& [key, node] : t) {
    const std::string k(key.str());
    if (k == "ignore") {
      const toml::array* arr = node.as_array();
      FT_CHECK_INPUT(arr, at_line(source, node), "[", section, "] ignore must be an array of names");
      for (const toml::node& e : *arr) {
        const auto s = e.value<std::string>();
        FT_CHECK_INPUT(s && !s->empty(), at_line(source, e), "[", section,
                       "] ignore holds a value that is not a non-empty string");
        m.ignore.push_back(*s);
      }
      continue;
    }
    const auto target = node.value<std::string>();
    FT_CHECK_INPUT(node.is_string() && target && !target->empty(), at_line(source, node), "[", section,
                   "] ", k, " must be a model name in quotes (recording name = \"model name\")");
    m.pairs.emplace_back(k, *target);
  }
  return m;
}

}  // namespace

bool glob_match(const std::string& pattern, const std::string& text) {
  // Iterative match with backtracking to the last '*': linear in practice, no recursion.
  size_t p = 0, t = 0, star = std::string::npos, mark = 0;
  while (t < text.size()) {
    if (p < pattern.size() && pattern[p] == '*') {
      star = p++;
      mark = t;
    } else if (p < pattern.size() && pattern[p] == text[t]) {
      ++p;
      ++t;
    } else if (star != std::string::npos) {
      p = star + 1;
      t = ++mark;
    } else {
      return false;
    }
  }
  while (p < pattern.size() && pattern[p] == '*') ++p;
  return p == pattern.size();
}

bool NameMapping::ignores(const std::string& recording_name) const {
  for (const std::string& pat : ignore)
    if (glob_match(pat, recording_name)) return true;
  return false;
}

RecordingMapping parse_mapping(const std::string& toml_text, const std::string& source) {
  const toml::table root = core::parse_toml_text(toml_text, source);
  RecordingMapping m;
  m.source = source;
  for (const auto& [key, node] : root) {
    const std::string k(key.str());
    if (k == "description") {
      FT_CHECK_INPUT(node.is_string(), at_line(source, node), "description must be a string");
    } else if (k == "markers" || k == "glove") {
      const toml::table* t = node.as_table();
      FT_CHECK_INPUT(t, at_line(source, node), k, " must be a table ([", k, "])");
      (k == "markers" ? m.markers : m.glove) = parse_section(*t, k, source);
    } else {
      throw core::InputError(at_line(source, node),
                       "unknown key '" + k + "'; expected [markers], [glove] or description");
    }
  }
  return m;
}

RecordingMapping read_mapping(const std::string& path) {
  return parse_mapping(core::read_text_file(path), path);
}

std::vector<int> resolve_mapping(const NameMapping& mapping, const std::vector<std::string>& recording_names,
                                 const std::vector<std::string>& model_names, const std::string& kind,
                                 const std::string& where) {
  std::map<std::string, int> rec_index, model_index;
  for (size_t i = 0; i < recording_names.size(); ++i) rec_index.emplace(recording_names[i], int(i));
  for (size_t i = 0; i < model_names.size(); ++i) model_index.emplace(model_names[i], int(i));

  std::vector<std::pair<std::string, std::string>> pairs = mapping.pairs;
  if (!mapping.present)
    for (const std::string& n : model_names) pairs.emplace_back(n, n);  // identity by name

  std::vector<int> source_of(model_names.size(), -1);
  std::vector<std::vector<std::string>> feeders(model_names.size());
  std::set<std::string> mapped_from;
  std::vector<std::string> absent, not_model, both;
  for (const auto& [from, to] : pairs) {
    mapped_from.insert(from);
    const auto r = rec_index.find(from);
    const auto t = model_index.find(to);
    if (mapping.ignores(from)) both.push_back(from);
    if (r == rec_index.end()) absent.push_back(from);
    if (t == model_index.end()) {
      not_model.push_back(to + " (from " + from + ")");
      continue;
    }
    feeders[size_t(t->second)].push_back(from);
    if (r != rec_index.end()) source_of[size_t(t->second)] = r->second;
  }
  std::vector<std::string> unmapped_recording, unfed_model, twice;
  for (const std::string& n : recording_names)
    if (!mapped_from.count(n) && !mapping.ignores(n)) unmapped_recording.push_back(n);
  if (!mapping.present && !unmapped_recording.empty()) {
    // Without a table there is nowhere to list what to leave out: extra names are skipped.
    core::log_info(where, ": ", unmapped_recording.size(), " recording ", kind,
             "s not in the hand model are left out: ", core::join(unmapped_recording));
    unmapped_recording.clear();
  }
  for (size_t i = 0; i < model_names.size(); ++i) {
    if (feeders[i].size() > 1) twice.push_back(model_names[i] + " (from " + core::join(feeders[i]) + ")");
    else if (source_of[i] < 0 && feeders[i].empty()) unfed_model.push_back(model_names[i]);
  }
  std::ostringstream msg;
  int problems = 0;
  auto add = [&](const std::vector<std::string>& v, const std::string& what) {
    if (v.empty()) return;
    msg << (problems++ ? "; " : "") << what << " (" << v.size() << "): " << core::join(v);
  };
  add(unmapped_recording, "recording " + kind + "s neither mapped nor ignored");
  // Without a table the "mapped" names are the model's own.
  add(absent, mapping.present ? "mapped " + kind + "s missing from the recording"
                              : "hand-model " + kind + "s the recording lacks");
  add(not_model, "targets that are not hand-model names");
  add(unfed_model, "hand-model names nothing maps to");
  add(twice, "hand-model names mapped more than once");
  add(both, kind + "s both mapped and ignored");
  if (problems > 0) {
    const std::string how = mapping.present ? "mapping " + std::string("(") + kind + "s)"
                                            : "identity mapping (no mapping table for " + kind + "s)";
    // Without a table the names must match the model's: say how to rename them.
    const std::string hint = mapping.present ? std::string()
                                             : "; name the recording's " + kind +
                                                   "s for the model with a mapping file (--map MAP.toml, "
                                                   "see 'Mapping files' in docs/data.md)";
    throw core::InputError(where, "the " + how + " does not fit: " + msg.str() + hint);
  }
  return source_of;
}

MarkerRecording select_markers(const MarkerRecording& rec, const std::vector<int>& source_of,
                               const std::vector<std::string>& names) {
  FT_ASSERT(source_of.size() == names.size(), source_of.size(), " sources for ", names.size(), " names");
  MarkerRecording out;
  out.names = names;
  out.rate_hz = rec.rate_hz;
  out.time = rec.time;
  out.source = rec.source;
  const size_t T = rec.time.size(), M = rec.names.size(), K = names.size();
  out.p.assign(T * K * 3, std::numeric_limits<float>::quiet_NaN());
  out.visible.assign(T * K, 0);
  for (size_t t = 0; t < T; ++t) {
    for (size_t k = 0; k < K; ++k) {
      if (source_of[k] < 0) continue;
      const size_t from = t * M + size_t(source_of[k]), to = t * K + k;
      out.visible[to] = rec.visible[from];
      for (int c = 0; c < 3; ++c) out.p[to * 3 + size_t(c)] = rec.p[from * 3 + size_t(c)];
    }
  }
  return out;
}

MarkerRecording apply_marker_mapping(const MarkerRecording& rec, const RecordingMapping& mapping,
                                     const std::vector<std::string>& model_marker_names) {
  const std::string where = rec.source + (mapping.source.empty() ? "" : " with " + mapping.source);
  return select_markers(rec, resolve_mapping(mapping.markers, rec.names, model_marker_names, "marker", where),
                        model_marker_names);
}

std::vector<float> glove_sensor_orientations(const GloveRecording& glove, const RecordingMapping& mapping,
                                             const std::vector<std::string>& model_sensor_names) {
  const std::string where = glove.source + (mapping.source.empty() ? "" : " with " + mapping.source);
  const std::vector<int> src =
      resolve_mapping(mapping.glove, glove.joint_names(), model_sensor_names, "glove joint", where);
  const std::vector<double> q_WJ = glove_world_rotations(glove);
  const size_t T = glove.time.size(), J = glove.joints.size(), S = model_sensor_names.size();
  std::vector<float> out(T * S * 4);
  for (size_t t = 0; t < T; ++t)
    for (size_t s = 0; s < S; ++s)
      for (int c = 0; c < 4; ++c)
        out[(t * S + s) * 4 + size_t(c)] = float(q_WJ[(t * J + size_t(src[s])) * 4 + size_t(c)]);
  return out;
}

}  // namespace fingertrack::io
