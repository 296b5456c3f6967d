#pragma once
// Thin layer over the HDF5 C++ API for the session files (private to libs/io): every
// failure becomes an InputError naming the file and the object, with HDF5's own innermost
// reason instead of its error stack on stderr.
#include <H5Cpp.h>

#include <cstdint>
#include <string>
#include <vector>

namespace fingertrack::h5 {

// While alive: HDF5 prints nothing and the innermost message of the last failure is kept.
class ErrorCapture {
 public:
  ErrorCapture();
  ~ErrorCapture();
  ErrorCapture(const ErrorCapture&) = delete;
  ErrorCapture& operator=(const ErrorCapture&) = delete;
  // "truncated file: eof = ..." or, failing that, the C++ exception's text.
  std::string reason(const H5::Exception& e) const;
  std::string last() const { return last_; }
  // Forgets a failure that was expected (a probe), so it is not reported for a later one.
  void clear() const { last_.clear(); }

 private:
  static herr_t on_error(hid_t stack, void* self);
  H5E_auto2_t old_func_ = nullptr;
  void* old_data_ = nullptr;
  mutable std::string last_;
};

enum class Elem { kFloat32, kFloat64, kUInt8 };
const char* to_string(Elem e);

std::string shape_string(const std::vector<hsize_t>& dims);

// Reading. `file` names the file in messages; object paths are absolute ("/markers/p_W").
class Reader {
 public:
  // Throws InputError(file, ...) when the file is missing, not HDF5 or unreadable.
  explicit Reader(const std::string& file);
  const std::string& file() const { return file_; }

  bool exists(const std::string& path) const;  // a link along every component of the path
  bool has_attribute(const std::string& name) const;

  // Root attributes: a scalar string (fixed or variable length), a number (any integer or
  // float type), a 1-D list of strings (empty for a null or zero-sized dataspace).
  std::string attr_string(const std::string& name) const;
  double attr_number(const std::string& name) const;
  std::vector<std::string> attr_strings(const std::string& name) const;

  // Shape of a dataset that must exist and hold `elem`; `rank` is checked too.
  std::vector<hsize_t> dataset_shape(const std::string& path, Elem elem, int rank) const;
  // Reads a whole dataset whose shape must be `expected` (already checked by the caller
  // with dataset_shape, re-checked here) into `out`.
  void read(const std::string& path, const std::vector<hsize_t>& expected, std::vector<float>* out) const;
  void read(const std::string& path, const std::vector<hsize_t>& expected, std::vector<double>* out) const;
  void read(const std::string& path, const std::vector<hsize_t>& expected, std::vector<uint8_t>* out) const;

 private:
  [[noreturn]] void fail(const std::string& object, const std::string& what) const;
  [[noreturn]] void fail_h5(const std::string& object, const H5::Exception& e) const;
  H5::DataSet open_dataset(const std::string& path, Elem elem) const;
  void read_raw(const std::string& path, Elem elem, const std::vector<hsize_t>& expected, void* buf,
                size_t count) const;

  std::string file_;
  ErrorCapture capture_;
  H5::H5File h5_;
};

// Writing: a new file (truncating any previous one at that path).
class Writer {
 public:
  Writer(const std::string& h5_path, const std::string& display_name);
  void group(const std::string& path);
  void attr_string(const std::string& name, const std::string& value);
  void attr_int(const std::string& name, int64_t value);
  void attr_double(const std::string& name, double value);
  void attr_strings(const std::string& name, const std::vector<std::string>& values);
  // Chunked along the first dimension (up to `chunk_frames` rows), shuffle + gzip.
  void dataset(const std::string& path, const std::vector<hsize_t>& dims, const float* data);
  void dataset(const std::string& path, const std::vector<hsize_t>& dims, const double* data);
  void dataset(const std::string& path, const std::vector<hsize_t>& dims, const uint8_t* data);
  void close();

  static constexpr hsize_t kChunkFrames = 1024;
  static constexpr int kGzipLevel = 4;

 private:
  [[noreturn]] void fail_h5(const std::string& object, const H5::Exception& e) const;
  void write_raw(const std::string& path, const std::vector<hsize_t>& dims, Elem elem,
                 const void* data);
  std::string display_;
  ErrorCapture capture_;
  H5::H5File h5_;
};

}  // namespace fingertrack::h5
