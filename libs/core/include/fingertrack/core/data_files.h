#pragma once
// The toolkit's data files (configs/, scripts/, reference/pavllo2018/) are found relative
// to the running executable, never by a path compiled in from the build machine:
//   <prefix>/bin/fingertrack  ->  <prefix>/share/fingertrack/configs/...
// The build tree has the same layout (build/share/fingertrack links to the source tree's
// folders, made by CMake), so a build and an install behave alike.
#include <string>

namespace fingertrack::core {

// The folder of data files: $FINGERTRACK_DATA_DIR when set (and non-empty), else
// <folder of the executable>/../share/fingertrack. Not checked for existence.
std::string data_dir();
// data_dir() + "/" + relative, e.g. data_file("configs/sim/default.toml").
std::string data_file(const std::string& relative);
// The running executable (/proc/self/exe), or "" when it cannot be read.
std::string executable_path();

}  // namespace fingertrack::core
