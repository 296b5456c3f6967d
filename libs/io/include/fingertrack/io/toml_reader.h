#pragma once
// Strict TOML reading shared by the config readers (simulator scenarios, gesture libraries,
// manifests, mappings): syntax errors and node positions as "file:line", and TomlReader,
// which makes every key of a table accounted for, so finish() can reject the rest by name.
// Include it only from .cpp files: toml++ is a large header. (libs/hand reads its configs
// itself: it sits below io.)
#include <toml++/toml.h>

#include <Eigen/Core>
#include <cstdint>
#include <set>
#include <string>
#include <vector>

namespace fingertrack::io {

// Parses a file (or text, `source` naming it in messages); a syntax error becomes
// InputError("<source>:<line>", "TOML syntax error: <description>").
toml::table parse_toml_file(const std::string& path);
toml::table parse_toml_text(const std::string& text, const std::string& source);
// "<source>:<line>" of a node, or just `source` when the node is null or has no position.
std::string toml_where(const std::string& source, const toml::node* node);

class TomlReader {
 public:
  // `prefix` is the dotted path of this table inside the file ("" at the root); it names
  // keys in messages ("optics.noise_mm").
  TomlReader(const toml::table& table, std::string file, std::string prefix);

  bool has(const std::string& key) const;
  // get_*: the value, or `fallback` when the key is absent; InputError naming file:line and
  // the dotted key for a value of the wrong type or a non-finite number.
  double get_double(const std::string& key, double fallback);
  int64_t get_int(const std::string& key, int64_t fallback);
  // An integer that must fit an int (config counts): 4294967297 is refused, not read as 1.
  int get_int32(const std::string& key, int fallback);
  bool get_bool(const std::string& key, bool fallback);
  std::string get_string(const std::string& key, const std::string& fallback);
  // A number array; `size` >= 0 requires exactly that many values.
  std::vector<double> get_doubles(const std::string& key, const std::vector<double>& fallback,
                                  int size = -1);
  std::vector<std::string> get_strings(const std::string& key,
                                       const std::vector<std::string>& fallback);
  Eigen::Vector3d get_vec3(const std::string& key, const Eigen::Vector3d& fallback);
  // [lo, hi] with lo <= hi; *lo, *hi untouched when the key is absent.
  void get_range(const std::string& key, double* lo, double* hi);
  // Sub-table / array; nullptr when absent. Marks the key as read.
  const toml::table* table(const std::string& key);
  const toml::array* array(const std::string& key);

  // Throws InputError naming the first key that no get_* / table / array asked for.
  void finish() const;

  // "file:line" of a key (or of this table when key is empty).
  std::string where(const std::string& key = "") const;
  std::string path(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }
  const std::string& file() const { return file_; }
  // InputError(where(key), "'<path(key)>' <what>").
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;

 private:
  const toml::node* node(const std::string& key);
  const toml::table& table_;
  std::string file_, prefix_;
  std::set<std::string> used_;
};

}  // namespace fingertrack::io
