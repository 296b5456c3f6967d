#pragma once
// Output discipline: files are written under a temporary name and renamed when complete,
// so an interrupted or failed command never leaves a truncated file under the final name.
#include <string>
#include <vector>

namespace fingertrack::core {

class AtomicOutput {
 public:
  explicit AtomicOutput(std::string final_path);
  ~AtomicOutput();  // removes the temporary file unless commit() succeeded
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;

  const std::string& temp_path() const { return temp_path_; }
  const std::string& final_path() const { return final_path_; }
  // Renames the temporary file to the final path (throws InputError on failure).
  void commit();

 private:
  std::string final_path_, temp_path_;
  bool committed_ = false;
};

// Writes `text` to `path` atomically.
void write_text_file_atomic(const std::string& path, const std::string& text);
// Reads a whole text file; throws InputError(path, ...) when it cannot, when the path is not
// a regular file (a device, a directory) or when it is larger than 256 MB.
std::string read_text_file(const std::string& path);

// Prepares an output directory: creates it, or accepts an existing empty one. An existing
// directory holding files is refused with InputError unless `force`.
void prepare_output_dir(const std::string& dir, bool force);

bool path_exists(const std::string& path);
// Checks, before any work, that a command can write the file `path`: its folder exists, it
// is not a directory, and it does not exist yet unless `force`. Throws InputError(path, ...).
void check_output_file(const std::string& path, bool force);
// Whether two paths name the same file (symlinks and ./.. resolved; the file need not exist).
bool same_path(const std::string& a, const std::string& b);

}  // namespace fingertrack::core
