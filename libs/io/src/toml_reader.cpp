#include "fingertrack/io/toml_reader.h"

#include <cmath>
#include <limits>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"

namespace fingertrack::io {

TomlReader::TomlReader(const toml::table& table, std::string file, std::string prefix)
    : table_(table), file_(std::move(file)), prefix_(std::move(prefix)) {}

bool TomlReader::has(const std::string& key) const { return table_.contains(key); }

std::string toml_where(const std::string& source, const toml::node* node) {
  if (node && node->source().begin.line > 0)
    return source + ":" + std::to_string(node->source().begin.line);
  return source;
}

std::string TomlReader::where(const std::string& key) const {
  return toml_where(file_, key.empty() ? &table_ : table_.get(key));
}

void TomlReader::fail(const std::string& key, const std::string& what) const {
  throw core::InputError(where(key), "'" + path(key) + "' " + what);
}

const toml::node* TomlReader::node(const std::string& key) {
  used_.insert(key);
  return table_.get(key);
}

double TomlReader::get_double(const std::string& key, double fallback) {
  const toml::node* n = node(key);
  if (!n) return fallback;
  double v;
  if (auto f = n->as_floating_point()) v = f->get();
  else if (auto i = n->as_integer()) v = double(i->get());
  else fail(key, "must be a number");
  if (!std::isfinite(v)) fail(key, "must be finite");
  return v;
}

int64_t TomlReader::get_int(const std::string& key, int64_t fallback) {
  const toml::node* n = node(key);
  if (!n) return fallback;
  auto i = n->as_integer();
  if (!i) fail(key, "must be an integer");
  return i->get();
}

int TomlReader::get_int32(const std::string& key, int fallback) {
  const int64_t v = get_int(key, fallback);
  if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
    fail(key, "= " + std::to_string(v) + " is out of range for a count");
  return int(v);
}

bool TomlReader::get_bool(const std::string& key, bool fallback) {
  const toml::node* n = node(key);
  if (!n) return fallback;
  auto b = n->as_boolean();
  if (!b) fail(key, "must be true or false");
  return b->get();
}

std::string TomlReader::get_string(const std::string& key, const std::string& fallback) {
  const toml::node* n = node(key);
  if (!n) return fallback;
  auto s = n->as_string();
  if (!s) fail(key, "must be a string");
  return s->get();
}

std::vector<double> TomlReader::get_doubles(const std::string& key,
                                            const std::vector<double>& fallback, int size) {
  const toml::node* n = node(key);
  if (!n) return fallback;
  auto a = n->as_array();
  if (!a) fail(key, "must be an array of numbers");
  std::vector<double> out;
  for (const toml::node& e : *a) {
    if (auto f = e.as_floating_point()) out.push_back(f->get());
    else if (auto i = e.as_integer()) out.push_back(double(i->get()));
    else fail(key, "must be an array of numbers");
    if (!std::isfinite(out.back())) fail(key, "must hold finite numbers");
  }
  if (size >= 0 && int(out.size()) != size)
    fail(key, "must hold " + std::to_string(size) + " numbers, not " + std::to_string(out.size()));
  return out;
}

std::vector<std::string> TomlReader::get_strings(const std::string& key,
                                                 const std::vector<std::string>& fallback) {
  const toml::node* n = node(key);
  if (!n) return fallback;
  auto a = n->as_array();
  if (!a) fail(key, "must be an array of strings");
  std::vector<std::string> out;
  for (const toml::node& e : *a) {
    auto s = e.as_string();
    if (!s) fail(key, "must be an array of strings");
    out.push_back(s->get());
  }
  return out;
}

Eigen::Vector3d TomlReader::get_vec3(const std::string& key, const Eigen::Vector3d& fallback) {
  if (!has(key)) {
    used_.insert(key);
    return fallback;
  }
  const std::vector<double> v = get_doubles(key, {}, 3);
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

void TomlReader::get_range(const std::string& key, double* lo, double* hi) {
  if (!has(key)) {
    used_.insert(key);
    return;
  }
  const std::vector<double> v = get_doubles(key, {}, 2);
  if (v[0] > v[1]) fail(key, "must be [low, high] with low <= high");
  *lo = v[0];
  *hi = v[1];
}

const toml::table* TomlReader::table(const std::string& key) {
  const toml::node* n = node(key);
  if (!n) return nullptr;
  auto t = n->as_table();
  if (!t) fail(key, "must be a table");
  return t;
}

const toml::array* TomlReader::array(const std::string& key) {
  const toml::node* n = node(key);
  if (!n) return nullptr;
  auto a = n->as_array();
  if (!a) fail(key, "must be an array");
  return a;
}

void TomlReader::finish() const {
  for (auto&& [k, v] : table_) {
    const std::string key(k.str());
    if (!used_.count(key)) throw core::InputError(toml_where(file_, &v), "unknown key '" + path(key) + "'");
  }
}

toml::table parse_toml_text(const std::string& text, const std::string& source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw core::InputError(source + ":" + std::to_string(e.source().begin.line),
                     std::string("TOML syntax error: ") + std::string(e.description()));
  }
}

toml::table parse_toml_file(const std::string& path) {
  return parse_toml_text(core::read_text_file(path), path);
}

}  // namespace fingertrack::io
