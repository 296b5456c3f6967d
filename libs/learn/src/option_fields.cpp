// The typed-field engine (option_fields.h): reading, printing and applying fields.
#include "option_fields.h"

#include <algorithm>
#include <cstdint>
#include <map>
#include <sstream>

#include "fingertrack/core/error.h"

namespace fingertrack::learn::detail {

// "\"a\", \"b\" or \"c\"".
std::string choices(const std::vector<std::string>& names) {
  std::string s;
  for (size_t i = 0; i < names.size(); ++i)
    s += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + ("\"" + names[i] + "\"");
  return s;
}

int index_of(const std::vector<std::string>& names, const std::string& text, const std::string& what,
             const std::string& where) {
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == text) return int(i);
  throw core::InputError(where, what + " \"" + text + "\": expected " + choices(names));
}

namespace {

// The numeric value of an int or double field is not 0.
bool nonzero(FieldType type, const void* ptr) {
  if (type == FieldType::kInt) return *static_cast<const int*>(ptr) != 0;
  if (type == FieldType::kDouble) return *static_cast<const double*>(ptr) != 0.0;
  return false;
}

void clear_value(FieldType type, void* ptr) {
  if (type == FieldType::kInt) *static_cast<int*>(ptr) = 0;
  if (type == FieldType::kDouble) *static_cast<double*>(ptr) = 0.0;
}

std::string fmt_double(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  std::string s = os.str();
  // TOML needs a decimal point or exponent to read the value back as a float.
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

}  // namespace

void set_field(const Field& f, core::TomlReader& r, const std::string& key) {
  const std::string where = r.where(key);
  switch (f.type) {
    case FieldType::kBool: *static_cast<bool*>(f.ptr) = r.get_bool(key, false); break;
    case FieldType::kInt: *static_cast<int*>(f.ptr) = r.get_int32(key, 0); break;
    case FieldType::kUInt64: {
      const int64_t v = r.get_int(key, 0);
      if (v < 0) r.fail(key, "must be a non-negative integer, got " + std::to_string(v));
      *static_cast<uint64_t*>(f.ptr) = uint64_t(v);
      break;
    }
    case FieldType::kDouble: *static_cast<double*>(f.ptr) = r.get_double(key, 0.0); break;
    case FieldType::kFloat: *static_cast<float*>(f.ptr) = float(r.get_double(key, 0.0)); break;
    case FieldType::kString: *static_cast<std::string*>(f.ptr) = r.get_string(key, ""); break;
    case FieldType::kEnum:
      f.set_index(index_of(*f.names, r.get_string(key, ""), "'" + f.key + "' =", where));
      break;
    case FieldType::kIntList: *static_cast<std::vector<int>*>(f.ptr) = r.get_ints(key, {}); break;
    case FieldType::kDoubleList: *static_cast<std::vector<double>*>(f.ptr) = r.get_doubles(key, {}); break;
    case FieldType::kStringList:
      *static_cast<std::vector<std::string>*>(f.ptr) = r.get_strings(key, {});
      break;
    case FieldType::kCountMap: {
      if (const toml::node* n = r.node().get(key); n && !n->is_table())
        r.fail(key, "must be a table {count = weight}, got " + core::toml_text_of(*n));
      core::TomlReader counts(*r.table(key), r.file(), f.key);
      std::map<int, double> m;
      for (const auto& [k, v] : counts.node()) {
        const std::string ks(k.str());
        int count = -1;
        try {
          size_t used = 0;
          count = std::stoi(ks, &used);
          if (used != ks.size()) count = -1;
        } catch (const std::exception&) {
          count = -1;
        }
        if (count < 0)
          counts.fail_rule("'" + f.key + "' key '" + ks + "' must be a number of dropped markers (0, 1, 2, ...)", ks);
        m[count] = counts.get_double(ks, 0.0);
      }
      *static_cast<std::map<int, double>*>(f.ptr) = m;
      break;
    }
  }
  if (!f.partner.empty() && nonzero(f.type, f.ptr)) clear_value(f.partner_type, f.partner_ptr);
}

std::string field_value(const Field& f) {
  std::ostringstream os;
  switch (f.type) {
    case FieldType::kBool: os << (*static_cast<bool*>(f.ptr) ? "true" : "false"); break;
    case FieldType::kInt: os << *static_cast<int*>(f.ptr); break;
    case FieldType::kUInt64: os << *static_cast<uint64_t*>(f.ptr); break;
    case FieldType::kDouble: os << fmt_double(*static_cast<double*>(f.ptr)); break;
    case FieldType::kFloat: os << fmt_double(double(*static_cast<float*>(f.ptr))); break;
    case FieldType::kString: os << core::toml_quote(*static_cast<std::string*>(f.ptr)); break;
    case FieldType::kEnum: os << core::toml_quote((*f.names)[size_t(f.get_index())]); break;
    case FieldType::kIntList: {
      const auto& v = *static_cast<std::vector<int>*>(f.ptr);
      os << "[";
      for (size_t i = 0; i < v.size(); ++i) os << (i ? ", " : "") << v[i];
      os << "]";
      break;
    }
    case FieldType::kDoubleList: {
      const auto& v = *static_cast<std::vector<double>*>(f.ptr);
      os << "[";
      for (size_t i = 0; i < v.size(); ++i) os << (i ? ", " : "") << fmt_double(v[i]);
      os << "]";
      break;
    }
    case FieldType::kStringList: {
      const auto& v = *static_cast<std::vector<std::string>*>(f.ptr);
      os << "[";
      for (size_t i = 0; i < v.size(); ++i) os << (i ? ", " : "") << core::toml_quote(v[i]);
      os << "]";
      break;
    }
    case FieldType::kCountMap: {
      const auto& m = *static_cast<std::map<int, double>*>(f.ptr);
      os << "{";
      bool first = true;
      for (const auto& [k, w] : m) {
        os << (first ? " " : ", ") << k << " = " << fmt_double(w);
        first = false;
      }
      os << (m.empty() ? "}" : " }");
      break;
    }
  }
  return os.str();
}

// `set`: keys of frames / seconds pairs given a non-zero value in this file so far.
void apply_table(std::vector<Field>& fields, const toml::table& t, const std::string& prefix,
                 const std::string& source, std::set<std::string>* set) {
  core::TomlReader r(t, source, prefix.empty() ? "" : prefix.substr(0, prefix.size() - 1));
  for (const auto& [k, node] : t) {
    const std::string leaf(k.str());
    const std::string key = prefix + leaf;
    auto it = std::find_if(fields.begin(), fields.end(),
                           [&](const Field& f) { return f.key == key; });
    if (it != fields.end()) {
      set_field(*it, r, leaf);
      if (!it->partner.empty() && nonzero(it->type, it->ptr)) {
        FT_CHECK_INPUT(!set->count(it->partner), r.where(leaf), "'", key, "' and '", it->partner,
                       "' are both set: give the one in frames or the one in seconds");
        set->insert(key);
      }
      continue;
    }
    const bool is_section =
        std::any_of(fields.begin(), fields.end(),
                    [&](const Field& f) { return f.key.rfind(key + ".", 0) == 0; });
    if (is_section && node.is_table()) {
      apply_table(fields, *r.table(leaf), key + ".", source, set);
      continue;
    }
    r.fail_unknown(leaf, "(see configs/train/reference.toml for the known keys)");
  }
}

}  // namespace fingertrack::learn::detail
