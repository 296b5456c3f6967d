#pragma once
// Strict reading of a TOML table (private to libs/sim): every key must be read by the
// caller, finish() rejects the rest, naming the key and the file. toml++ stays out of the
// public headers.
#include <toml++/toml.h>

#include <Eigen/Core>
#include <set>
#include <string>
#include <vector>

namespace fingertrack::sim::detail {

class TomlReader {
 public:
  // `prefix` is the dotted path of this table inside the file ("" at the root).
  TomlReader(const toml::table& table, std::string file, std::string prefix);

  bool has(const std::string& key) const;
  double get_double(const std::string& key, double fallback);
  int64_t get_int(const std::string& key, int64_t fallback);
  bool get_bool(const std::string& key, bool fallback);
  std::string get_string(const std::string& key, const std::string& fallback);
  // A number array; `size` >= 0 requires exactly that many values.
  std::vector<double> get_doubles(const std::string& key, const std::vector<double>& fallback,
                                  int size = -1);
  std::vector<std::string> get_strings(const std::string& key,
                                       const std::vector<std::string>& fallback);
  Eigen::Vector3d get_vec3(const std::string& key, const Eigen::Vector3d& fallback);
  // [lo, hi] with lo <= hi.
  void get_range(const std::string& key, double* lo, double* hi);
  // Sub-table / array of tables; nullptr when absent. Marks the key as read.
  const toml::table* table(const std::string& key);
  const toml::array* array(const std::string& key);

  // Throws InputError naming the first key that no get_* asked for.
  void finish() const;

  // "file:line" of a key (or of this table when key is empty).
  std::string where(const std::string& key = "") const;
  std::string path(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }
  const std::string& file() const { return file_; }
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;

 private:
  const toml::node* node(const std::string& key);
  const toml::table& table_;
  std::string file_, prefix_;
  std::set<std::string> used_;
};

// Parses a file (or text, `source` naming it) into a table; syntax errors become
// InputError("file:line", description).
toml::table parse_toml_file(const std::string& path);
toml::table parse_toml_text(const std::string& text, const std::string& source);

}  // namespace fingertrack::sim::detail
