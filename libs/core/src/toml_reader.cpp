#include "fingertrack/core/toml_reader.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/strings.h"

namespace fingertrack::core {

TomlReader::TomlReader(const toml::table& table, std::string file, std::string prefix,
                       std::string context)
    : table_(table), file_(std::move(file)), prefix_(std::move(prefix)), context_(std::move(context)) {}

bool TomlReader::has(const std::string& key) const { return table_.contains(key); }

std::string toml_where(const std::string& source, const toml::node* node) {
  if (node && node->source().begin.line > 0)
    return source + ":" + std::to_string(node->source().begin.line);
  return source;
}

std::string toml_text_of(const toml::node& node) {
  std::ostringstream os;
  node.visit([&](auto&& v) { os << v; });
  return os.str();
}

std::string toml_quote(const std::string& s, bool literal_ok) {
  // A literal string holds neither its quote nor a control character (toml++ would still
  // write one with a newline in it when multi-line strings are off).
  const bool literal = literal_ok && std::none_of(s.begin(), s.end(), [](char c) {
    return c == '\'' || (static_cast<unsigned char>(c) < 0x20) || c == 0x7f;
  });
  if (literal) return "'" + s + "'";
  // One line (no multi-line strings): a value sits on its key's line.
  constexpr auto basic = toml::toml_formatter::default_flags &
                         ~(toml::format_flags::allow_literal_strings |
                           toml::format_flags::allow_multi_line_strings);
  std::ostringstream os;
  const toml::value<std::string> v(s);
  os << toml::toml_formatter(v, basic);
  return os.str();
}

std::string TomlReader::where(const std::string& key) const {
  return toml_where(file_, key.empty() ? &table_ : table_.get(key));
}

namespace {
// "'<key>' <what>", or "'<key>': <rest>" when what is ": <rest>".
std::string key_message(const std::string& path, const std::string& what) {
  return "'" + path + "'" + (what.rfind(':', 0) == 0 ? "" : " ") + what;
}
}  // namespace

void TomlReader::fail(const std::string& key, const std::string& what) const {
  throw InputError(where(key), lead() + key_message(path(key), what));
}

void TomlReader::fail_at(const toml::node* at, const std::string& key, const std::string& what) const {
  throw InputError(toml_where(file_, at ? at : &table_), lead() + key_message(path(key), what));
}

void TomlReader::fail_unknown(const std::string& key, const std::string& hint) const {
  throw InputError(where(key), lead() + "unknown key '" + path(key) + "'" + (hint.empty() ? "" : " " + hint));
}

void TomlReader::fail_rule(const std::string& what, const std::string& at_key) const {
  throw InputError(where(at_key), lead() + what);
}

const toml::node* TomlReader::lookup(const std::string& key) {
  used_.insert(key);
  return table_.get(key);
}

namespace {

// ", got <value>" for a type mismatch.
std::string got(const toml::node& n) { return ", got " + toml_text_of(n); }

bool number_of(const toml::node& n, double* out) {
  if (auto f = n.as_floating_point()) *out = f->get();
  else if (auto i = n.as_integer()) *out = double(i->get());
  else return false;
  return true;
}

}  // namespace

double TomlReader::get_double(const std::string& key, double fallback) {
  const toml::node* n = lookup(key);
  if (!n) return fallback;
  double v;
  if (!number_of(*n, &v)) fail(key, "must be a number" + got(*n));
  if (!std::isfinite(v)) fail(key, "must be finite");
  return v;
}

int64_t TomlReader::get_int(const std::string& key, int64_t fallback) {
  const toml::node* n = lookup(key);
  if (!n) return fallback;
  auto i = n->as_integer();
  if (!i) fail(key, "must be an integer" + got(*n));
  return i->get();
}

int TomlReader::get_int32(const std::string& key, int fallback) {
  const int64_t v = get_int(key, fallback);
  if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
    fail(key, "= " + std::to_string(v) + " is out of range for a count");
  return int(v);
}

bool TomlReader::get_bool(const std::string& key, bool fallback) {
  const toml::node* n = lookup(key);
  if (!n) return fallback;
  auto b = n->as_boolean();
  if (!b) fail(key, "must be true or false" + got(*n));
  return b->get();
}

std::string TomlReader::get_string(const std::string& key, const std::string& fallback) {
  const toml::node* n = lookup(key);
  if (!n) return fallback;
  auto s = n->as_string();
  if (!s) fail(key, "must be a string" + got(*n));
  return s->get();
}

std::vector<double> TomlReader::get_doubles(const std::string& key,
                                            const std::vector<double>& fallback, int size) {
  const toml::node* n = lookup(key);
  if (!n) return fallback;
  auto a = n->as_array();
  if (!a) fail(key, "must be an array of numbers" + got(*n));
  std::vector<double> out;
  for (const toml::node& e : *a) {
    double v;
    if (!number_of(e, &v)) fail_at(&e, key, "must be an array of numbers" + got(*n));
    if (!std::isfinite(v)) fail_at(&e, key, "must hold finite numbers");
    out.push_back(v);
  }
  if (size >= 0 && int(out.size()) != size)
    fail(key, "must hold " + std::to_string(size) + " numbers, not " + std::to_string(out.size()));
  return out;
}

std::vector<int> TomlReader::get_ints(const std::string& key, const std::vector<int>& fallback) {
  const toml::node* n = lookup(key);
  if (!n) return fallback;
  auto a = n->as_array();
  if (!a) fail(key, "must be an array of integers" + got(*n));
  std::vector<int> out;
  for (const toml::node& e : *a) {
    auto i = e.as_integer();
    if (!i) fail_at(&e, key, "must be an array of integers" + got(*n));
    if (i->get() < std::numeric_limits<int>::min() || i->get() > std::numeric_limits<int>::max())
      fail_at(&e, key, "holds " + std::to_string(i->get()) + ", out of range for an integer");
    out.push_back(int(i->get()));
  }
  return out;
}

std::vector<std::string> TomlReader::get_strings(const std::string& key,
                                                 const std::vector<std::string>& fallback) {
  const toml::node* n = lookup(key);
  if (!n) return fallback;
  auto a = n->as_array();
  if (!a) fail(key, "must be an array of strings" + got(*n));
  std::vector<std::string> out;
  for (const toml::node& e : *a) {
    auto s = e.as_string();
    if (!s) fail_at(&e, key, "must be an array of strings" + got(*n));
    out.push_back(s->get());
  }
  return out;
}

double TomlReader::element_double(const toml::node& element, const std::string& key) const {
  double v;
  if (!number_of(element, &v)) fail_at(&element, key, "must hold numbers" + got(element));
  if (!std::isfinite(v)) fail_at(&element, key, "must hold finite numbers");
  return v;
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
  const toml::node* n = lookup(key);
  if (!n) return nullptr;
  auto t = n->as_table();
  if (!t) fail(key, "must be a table" + got(*n));
  return t;
}

const toml::array* TomlReader::array(const std::string& key) {
  const toml::node* n = lookup(key);
  if (!n) return nullptr;
  auto a = n->as_array();
  if (!a) fail(key, "must be an array" + got(*n));
  return a;
}

const toml::node& TomlReader::require(const std::string& key) {
  const toml::node* n = lookup(key);
  if (!n) fail_rule("missing required key '" + path(key) + "'");
  return *n;
}

void TomlReader::finish(const std::string& hint) const {
  for (auto&& [k, v] : table_) {
    const std::string key(k.str());
    if (!used_.count(key)) fail_unknown(key, hint);
  }
}

void TomlReader::expect_keys(std::initializer_list<const char*> allowed) {
  std::vector<std::string> names(allowed.begin(), allowed.end());
  for (auto&& [k, v] : table_) {
    const std::string key(k.str());
    bool ok = false;
    for (const std::string& a : names) ok = ok || a == key;
    if (!ok) fail_unknown(key, "(allowed: " + join(names) + ")");
  }
  used_.insert(names.begin(), names.end());
}

toml::table parse_toml_text(const std::string& text, const std::string& source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw InputError(source + ":" + std::to_string(e.source().begin.line),
                     std::string("TOML syntax error: ") + std::string(e.description()));
  }
}

toml::table parse_toml_file(const std::string& path) {
  return parse_toml_text(read_text_file(path), path);
}

}  // namespace fingertrack::core
