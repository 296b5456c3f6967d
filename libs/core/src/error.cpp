#include "fingertrack/core/error.h"

#include <cstdio>

namespace fingertrack::core::detail {

void throw_internal(const char* expr, const char* file, int line, const std::string& msg) {
  std::ostringstream os;
  os << "internal error: " << msg << " (" << expr << " failed at " << file << ":" << line << ")";
  throw InternalError(os.str());
}

}  // namespace fingertrack::core::detail

namespace fingertrack::core {

std::string one_line_message(const std::string& message) {
  const size_t nl = message.find('\n');
  std::string first = message.substr(0, nl);
  while (!first.empty() && (first.back() == '\r' || first.back() == ' ')) first.pop_back();
  std::string out;
  out.reserve(first.size());
  for (unsigned char c : first) {
    if (c < 0x20 || c == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    } else {
      out += char(c);
    }
  }
  if (nl != std::string::npos) {
    size_t more = 0;
    for (size_t i = nl; i < message.size(); ++i) more += message[i] == '\n' && i + 1 < message.size();
    if (more > 0) out += " [" + std::to_string(more) + " more line(s) not shown]";
  }
  return out;
}

}  // namespace fingertrack::core
