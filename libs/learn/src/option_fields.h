#pragma once
// The typed-field engine behind TrainOptions (train_options.cpp): a Field names one setting
// (key, doc, type, where it lives); the engine reads one from TOML (through core's
// TomlReader, which names file:line, key and value in every message), prints it back, and
// applies a table of them. The key table itself is train_option_table.cpp. Private to learn.
#include <functional>
#include <set>
#include <string>
#include <vector>

#include "fingertrack/core/toml_reader.h"
#include "fingertrack/learn/train_options.h"

namespace fingertrack::learn::detail {

enum class FieldType { kBool, kInt, kUInt64, kDouble, kFloat, kString, kIntList, kDoubleList, kStringList,
                  kCountMap, kEnum };

struct Field {
  std::string key;
  std::string doc;
  FieldType type = FieldType::kBool;
  void* ptr = nullptr;
  // kEnum: the names and the value as an index into them.
  const std::vector<std::string>* names = nullptr;
  std::function<int()> get_index;
  std::function<void(int)> set_index;
  // The other key of a frames / seconds pair (marker.sequence.length / length_s): a non-zero
  // value set here clears it.
  std::string partner;
  FieldType partner_type = FieldType::kBool;
  void* partner_ptr = nullptr;
};

// The names of each enum, in the order of its values.
const std::vector<std::string>& target_names();
const std::vector<std::string>& occlusion_names();
const std::vector<std::string>& activation_names();
// "\"a\", \"b\" or \"c\"".
std::string choices(const std::vector<std::string>& names);
// names' index of text; InputError(where, "<what> \"text\": expected ...") otherwise.
int index_of(const std::vector<std::string>& names, const std::string& text, const std::string& what,
             const std::string& where);

// Every setting of *o, in the order the resolved config lists them (train_option_table.cpp).
std::vector<Field> fields_of(TrainOptions* o);

// Sets the field from the value at `key` of r's table, whose path r.path(key) is f.key
// (InputError "file:line: '<f.key>' must be <type>, got <value>" otherwise); a non-zero
// frames / seconds value clears its partner.
void set_field(const Field& f, core::TomlReader& r, const std::string& key);
// The field's value as TOML text.
std::string field_value(const Field& f);
// Applies every key of t (under prefix) to its field; unknown keys are an InputError. `set`:
// keys of frames / seconds pairs given a non-zero value in this file so far.
void apply_table(std::vector<Field>& fields, const toml::table& t, const std::string& prefix,
                 const std::string& source, std::set<std::string>* set);

}  // namespace fingertrack::learn::detail
