#pragma once
// Shared between session_validate.cpp and session.cpp (not a public header).
#include <string>

#include "fingertrack/io/session.h"

namespace fingertrack::io::detail {

// Which parts of a Session were loaded: a partial read validates only what it read.
struct SessionParts {
  bool markers = true;  // time, markers_p_W, markers_visible
  bool imu = true;
  bool truth = true;
  bool fused = true;
  bool pred = true;
};

// Root attributes only (names, version, fps, ...).
void validate_session_attributes(const Session& s, const std::string& where);
// Attributes plus the listed parts.
void validate_session_parts(const Session& s, const std::string& where, const SessionParts& parts);

}  // namespace fingertrack::io::detail
