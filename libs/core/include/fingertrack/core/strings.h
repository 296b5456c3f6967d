#pragma once
// Small text helpers shared by messages and parsers (one definition each).
#include <string>
#include <string_view>

namespace fingertrack::core {

// "a, b, c": the items (std::string, std::string_view or const char*) with sep between them.
template <class Range>
std::string join(const Range& items, std::string_view sep = ", ") {
  std::string s;
  bool first = true;
  for (const auto& item : items) {
    if (!first) s += sep;
    first = false;
    s += item;
  }
  return s;
}

// ASCII lower case (config values and file extensions are case-insensitive).
inline std::string to_lower(std::string s) {
  for (char& c : s)
    if (c >= 'A' && c <= 'Z') c = char(c - 'A' + 'a');
  return s;
}

}  // namespace fingertrack::core
