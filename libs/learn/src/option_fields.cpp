// The typed-field engine (option_fields.h): reading, printing and applying fields.
#include "option_fields.h"

#include <cmath>
#include <cstdint>
#include <limits>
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
bool nonzero(Kind kind, const void* ptr) {
  if (kind == Kind::kInt) return *static_cast<const int*>(ptr) != 0;
  if (kind == Kind::kDouble) return *static_cast<const double*>(ptr) != 0.0;
  return false;
}

void clear_value(Kind kind, void* ptr) {
  if (kind == Kind::kInt) *static_cast<int*>(ptr) = 0;
  if (kind == Kind::kDouble) *static_cast<double*>(ptr) = 0.0;
}

const char* kind_name(Kind k) {
  switch (k) {
    case Kind::kBool: return "true or false";
    case Kind::kInt: return "an integer";
    case Kind::kUInt64: return "a non-negative integer";
    case Kind::kDouble: return "a number";
    case Kind::kFloat: return "a number";
    case Kind::kString: return "a string";
    case Kind::kIntList: return "an array of integers";
    case Kind::kDoubleList: return "an array of numbers";
    case Kind::kStringList: return "an array of strings";
    case Kind::kCountMap: return "a table {count = weight}";
    case Kind::kEnum: return "a string";
  }
  return "?";
}

bool number_of(const toml::node& n, double* out) {
  if (auto v = n.as_floating_point()) { *out = v->get(); return true; }
  if (auto v = n.as_integer()) { *out = double(v->get()); return true; }
  return false;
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

std::string quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

}  // namespace

std::string where_of(const std::string& source, const toml::node& node) {
  const auto line = node.source().begin.line;
  return line > 0 ? source + ":" + std::to_string(line) : source;
}

void set_field(const Field& f, const toml::node& n, const std::string& where) {
  auto bad = [&]() {
    std::ostringstream os;
    n.visit([&](auto&& v) { os << v; });
    throw core::InputError(where, "'" + f.key + "' must be " + kind_name(f.kind) + ", got " + os.str());
  };
  switch (f.kind) {
    case Kind::kBool:
      if (!n.is_boolean()) bad();
      *static_cast<bool*>(f.ptr) = n.as_boolean()->get();
      break;
    case Kind::kInt: {
      if (!n.is_integer()) bad();
      const int64_t v = n.as_integer()->get();
      FT_CHECK_INPUT(v >= std::numeric_limits<int>::min() && v <= std::numeric_limits<int>::max(),
                     where, "'", f.key, "' = ", v, " is out of range");
      *static_cast<int*>(f.ptr) = int(v);
      break;
    }
    case Kind::kUInt64: {
      if (!n.is_integer() || n.as_integer()->get() < 0) bad();
      *static_cast<uint64_t*>(f.ptr) = uint64_t(n.as_integer()->get());
      break;
    }
    case Kind::kDouble: {
      double v;
      if (!number_of(n, &v)) bad();
      *static_cast<double*>(f.ptr) = v;
      break;
    }
    case Kind::kFloat: {
      double v;
      if (!number_of(n, &v)) bad();
      *static_cast<float*>(f.ptr) = float(v);
      break;
    }
    case Kind::kString:
      if (!n.is_string()) bad();
      *static_cast<std::string*>(f.ptr) = n.as_string()->get();
      break;
    case Kind::kEnum:
      if (!n.is_string()) bad();
      f.set_index(index_of(*f.names, n.as_string()->get(), f.key + " =", where));
      break;
    case Kind::kIntList: {
      const toml::array* a = n.as_array();
      if (!a) bad();
      std::vector<int> v;
      for (const toml::node& e : *a) {
        if (!e.is_integer()) bad();
        v.push_back(int(e.as_integer()->get()));
      }
      *static_cast<std::vector<int>*>(f.ptr) = v;
      break;
    }
    case Kind::kDoubleList: {
      const toml::array* a = n.as_array();
      if (!a) bad();
      std::vector<double> v;
      for (const toml::node& e : *a) {
        double x;
        if (!number_of(e, &x)) bad();
        v.push_back(x);
      }
      *static_cast<std::vector<double>*>(f.ptr) = v;
      break;
    }
    case Kind::kStringList: {
      const toml::array* a = n.as_array();
      if (!a) bad();
      std::vector<std::string> v;
      for (const toml::node& e : *a) {
        if (!e.is_string()) bad();
        v.push_back(e.as_string()->get());
      }
      *static_cast<std::vector<std::string>*>(f.ptr) = v;
      break;
    }
    case Kind::kCountMap: {
      const toml::table* t = n.as_table();
      if (!t) bad();
      std::map<int, double> m;
      for (const auto& [k, v] : *t) {
        const std::string ks(k.str());
        int count = -1;
        try {
          size_t used = 0;
          count = std::stoi(ks, &used);
          if (used != ks.size()) count = -1;
        } catch (const std::exception&) {
          count = -1;
        }
        FT_CHECK_INPUT(count >= 0, where, "'", f.key, "' key '", ks,
                       "' must be a number of dropped markers (0, 1, 2, ...)");
        double w;
        if (!number_of(v, &w)) bad();
        m[count] = w;
      }
      *static_cast<std::map<int, double>*>(f.ptr) = m;
      break;
    }
  }
  if (!f.partner.empty() && nonzero(f.kind, f.ptr)) clear_value(f.partner_kind, f.partner_ptr);
}

std::string field_value(const Field& f) {
  std::ostringstream os;
  switch (f.kind) {
    case Kind::kBool: os << (*static_cast<bool*>(f.ptr) ? "true" : "false"); break;
    case Kind::kInt: os << *static_cast<int*>(f.ptr); break;
    case Kind::kUInt64: os << *static_cast<uint64_t*>(f.ptr); break;
    case Kind::kDouble: os << fmt_double(*static_cast<double*>(f.ptr)); break;
    case Kind::kFloat: os << fmt_double(double(*static_cast<float*>(f.ptr))); break;
    case Kind::kString: os << quote(*static_cast<std::string*>(f.ptr)); break;
    case Kind::kEnum: os << quote((*f.names)[size_t(f.get_index())]); break;
    case Kind::kIntList: {
      const auto& v = *static_cast<std::vector<int>*>(f.ptr);
      os << "[";
      for (size_t i = 0; i < v.size(); ++i) os << (i ? ", " : "") << v[i];
      os << "]";
      break;
    }
    case Kind::kDoubleList: {
      const auto& v = *static_cast<std::vector<double>*>(f.ptr);
      os << "[";
      for (size_t i = 0; i < v.size(); ++i) os << (i ? ", " : "") << fmt_double(v[i]);
      os << "]";
      break;
    }
    case Kind::kStringList: {
      const auto& v = *static_cast<std::vector<std::string>*>(f.ptr);
      os << "[";
      for (size_t i = 0; i < v.size(); ++i) os << (i ? ", " : "") << quote(v[i]);
      os << "]";
      break;
    }
    case Kind::kCountMap: {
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
  for (const auto& [k, node] : t) {
    const std::string key = prefix + std::string(k.str());
    const std::string where = where_of(source, node);
    auto it = std::find_if(fields.begin(), fields.end(),
                           [&](const Field& f) { return f.key == key; });
    if (it != fields.end()) {
      set_field(*it, node, where + " (" + key + ")");
      if (!it->partner.empty() && nonzero(it->kind, it->ptr)) {
        FT_CHECK_INPUT(!set->count(it->partner), where, "'", key, "' and '", it->partner,
                       "' are both set: give the one in frames or the one in seconds");
        set->insert(key);
      }
      continue;
    }
    const bool is_section =
        std::any_of(fields.begin(), fields.end(),
                    [&](const Field& f) { return f.key.rfind(key + ".", 0) == 0; });
    if (is_section && node.is_table()) {
      apply_table(fields, *node.as_table(), key + ".", source, set);
      continue;
    }
    throw core::InputError(where, "unknown key '" + key + "' (see configs/train/reference.toml for " +
                                "the known keys)");
  }
}

}  // namespace fingertrack::learn::detail
