#include "fingertrack/core/files.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "fingertrack/core/error.h"

namespace fs = std::filesystem;

namespace fingertrack::core {

AtomicOutput::AtomicOutput(std::string final_path) : final_path_(std::move(final_path)) {
  const fs::path p(final_path_);
  temp_path_ = (p.parent_path() / ("." + p.filename().string() + ".tmp" +
                                   std::to_string(::getpid()))).string();
}

AtomicOutput::~AtomicOutput() {
  if (!committed_) {
    std::error_code ec;
    fs::remove(temp_path_, ec);
  }
}

void AtomicOutput::commit() {
  std::error_code ec;
  fs::rename(temp_path_, final_path_, ec);
  if (ec) throw InputError(final_path_, "cannot move the finished output into place: " + ec.message());
  committed_ = true;
}

void write_text_file_atomic(const std::string& path, const std::string& text) {
  AtomicOutput out(path);
  {
    std::ofstream f(out.temp_path(), std::ios::binary);
    if (!f) throw InputError(path, std::string("cannot open for writing: ") + std::strerror(errno));
    f << text;
    f.flush();
    if (!f) throw InputError(path, "write failed (disk full?)");
  }
  out.commit();
}

std::string read_text_file(const std::string& path) {
  // Config and text inputs are small: a device or a huge file is a mistake, not a config.
  constexpr uintmax_t kMaxBytes = uintmax_t(256) << 20;
  std::error_code ec;
  if (fs::exists(path, ec) && !fs::is_regular_file(path, ec))
    throw InputError(path, "is not a regular file");
  const uintmax_t size = fs::file_size(path, ec);
  if (!ec && size > kMaxBytes)
    throw InputError(path, "is " + std::to_string(size >> 20) + " MB; text inputs are limited to 256 MB");
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(path, std::string("cannot open: ") + std::strerror(errno));
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

void prepare_output_dir(const std::string& dir, bool force) {
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec)) throw InputError(dir, "exists and is not a directory");
    if (!force && !fs::is_empty(dir, ec))
      throw InputError(dir, "output directory holds other files; use --force to write into it");
    return;
  }
  fs::create_directories(dir, ec);
  if (ec) throw InputError(dir, "cannot create the output directory: " + ec.message());
}

bool same_path(const std::string& a, const std::string& b) {
  std::error_code ea, eb;
  const fs::path pa = fs::weakly_canonical(a, ea), pb = fs::weakly_canonical(b, eb);
  if (ea || eb) return fs::absolute(a).lexically_normal() == fs::absolute(b).lexically_normal();
  return pa == pb;
}

void check_output_file(const std::string& path, bool force) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw InputError(path, "is a directory, expected a file name");
  if (!force && fs::exists(path, ec)) throw InputError(path, "exists already (use --force to replace it)");
  const fs::path dir = fs::absolute(path).parent_path();
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw InputError(path, "its folder " + dir.string() + " is a file");
  if (!fs::is_directory(dir, ec)) throw InputError(path, "its folder " + dir.string() + " does not exist");
  // Before the work, not after it: a file created and removed in the folder (permissions,
  // read-only mounts, pseudo file systems), so a command does not run for minutes and then
  // fail on its output.
  const std::string probe = (dir / ("." + fs::path(path).filename().string() + ".probe" + std::to_string(::getpid()))).string();
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0600);
  if (fd < 0) throw InputError(path, "cannot write in its folder " + dir.string() + ": " + std::strerror(errno));
  ::close(fd);
  ::unlink(probe.c_str());
}

bool path_exists(const std::string& path) {
  std::error_code ec;
  return fs::exists(path, ec);
}

}  // namespace fingertrack::core
