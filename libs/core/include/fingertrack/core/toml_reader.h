#pragma once
// Strict TOML reading, the one layer every config reader uses (hand models, simulator
// scenarios, gesture libraries, manifests, mappings, dataset recipes, training options):
// syntax errors and node positions as "file:line", and TomlReader, which reads typed values
// and makes every key of a table accounted for, so finish() / expect_keys() can reject the
// rest by name. Every message reads "file:line: [context: ]'key' what is wrong".
// Include it only from .cpp files: toml++ is a large header.
#include <toml++/toml.h>

#include <Eigen/Core>
#include <cstdint>
#include <initializer_list>
#include <set>
#include <string>
#include <vector>

namespace fingertrack::core {

// Parses a file (or text, `source` naming it in messages); a syntax error becomes
// InputError("<source>:<line>", "TOML syntax error: <description>").
toml::table parse_toml_file(const std::string& path);
toml::table parse_toml_text(const std::string& text, const std::string& source);
// "<source>:<line>" of a node, or just `source` when the node is null or has no position.
std::string toml_where(const std::string& source, const toml::node* node);
// A value as TOML text for messages ("abc" quoted, [1, 2], a table as {...}).
std::string toml_text_of(const toml::node& node);
// A string as a one-line TOML string value, escaped by toml++: a basic string ("a \"b\"\n"), or
// with `literal_ok` a literal one ('a') where nothing needs escaping (the manifests' style).
std::string toml_quote(const std::string& s, bool literal_ok = false);

class TomlReader {
 public:
  // `prefix` is the dotted path of this table inside the file ("" at the root); it names
  // keys in messages ("optics.noise_mm"). `context`, when not empty, leads every message
  // ("[[bone]] 'index1': 'offset' must ...") for files whose tables are not dotted paths.
  TomlReader(const toml::table& table, std::string file, std::string prefix,
             std::string context = "");

  bool has(const std::string& key) const;
  // get_*: the value, or `fallback` when the key is absent; InputError naming file:line and
  // the dotted key for a value of the wrong type (with the value given) or a non-finite number.
  double get_double(const std::string& key, double fallback);
  int64_t get_int(const std::string& key, int64_t fallback);
  // An integer that must fit an int (config counts): 4294967297 is refused, not read as 1.
  int get_int32(const std::string& key, int fallback);
  bool get_bool(const std::string& key, bool fallback);
  std::string get_string(const std::string& key, const std::string& fallback);
  // A number array; `size` >= 0 requires exactly that many values.
  std::vector<double> get_doubles(const std::string& key, const std::vector<double>& fallback,
                                  int size = -1);
  // An integer array, each value fitting an int.
  std::vector<int> get_ints(const std::string& key, const std::vector<int>& fallback);
  std::vector<std::string> get_strings(const std::string& key,
                                       const std::vector<std::string>& fallback);
  // A number inside the array at `key` (a [min, max] pair of a list): type and finiteness
  // errors name the key at the element's line.
  double element_double(const toml::node& element, const std::string& key) const;
  Eigen::Vector3d get_vec3(const std::string& key, const Eigen::Vector3d& fallback);
  // [lo, hi] with lo <= hi; *lo, *hi untouched when the key is absent.
  void get_range(const std::string& key, double* lo, double* hi);
  // Sub-table / array; nullptr when absent. Marks the key as read.
  const toml::table* table(const std::string& key);
  const toml::array* array(const std::string& key);
  // The key's node (marks it as read); InputError "missing required key '<path>'" at this
  // table's line when absent.
  const toml::node& require(const std::string& key);

  // Throws InputError naming the first key that no get_* / table / array asked for; `hint`
  // follows the message ("(see configs/train/reference.toml for the known keys)").
  void finish(const std::string& hint = "") const;
  // A fixed schema: throws InputError naming the first key of the table not in `allowed`
  // (listing them); the allowed keys count as accounted for.
  void expect_keys(std::initializer_list<const char*> allowed);

  // "file:line" of a key (or of this table when key is empty).
  std::string where(const std::string& key = "") const;
  std::string path(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }
  const std::string& file() const { return file_; }
  const toml::table& node() const { return table_; }
  // InputError(where(key), "[context: ]'<path(key)>' <what>"); a `what` starting with ':'
  // follows the quote directly ("'parent': no bone named 'f9'").
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;
  // The same at the line of `at` (an array element, or the table when `key` is absent).
  [[noreturn]] void fail_at(const toml::node* at, const std::string& key, const std::string& what) const;
  // InputError(where(key), "[context: ]unknown key '<path(key)>'[ hint]").
  [[noreturn]] void fail_unknown(const std::string& key, const std::string& hint) const;
  // InputError(where(at_key), "[context: ]<what>"): a rule about several keys or the whole
  // table, placed at `at_key` (the table itself when empty).
  [[noreturn]] void fail_rule(const std::string& what, const std::string& at_key = "") const;

 private:
  const toml::node* lookup(const std::string& key);
  std::string lead() const { return context_.empty() ? "" : context_ + ": "; }
  const toml::table& table_;
  std::string file_, prefix_, context_;
  std::set<std::string> used_;
};

}  // namespace fingertrack::core
