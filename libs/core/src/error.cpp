#include "fingertrack/core/error.h"

namespace fingertrack::detail {

void throw_internal(const char* expr, const char* file, int line, const std::string& msg) {
  std::ostringstream os;
  os << "internal error: " << msg << " (" << expr << " failed at " << file << ":" << line << ")";
  throw InternalError(os.str());
}

}  // namespace fingertrack::detail
