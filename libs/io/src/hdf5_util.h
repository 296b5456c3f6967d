#pragma once
// Thin layer over the HDF5 C++ API for the toolkit's HDF5 files (private to libs/io): every
// failure becomes an InputError naming the file and the object, with HDF5's own innermost
// reason instead of its error stack on stderr.
//
// Damaged files: libhdf5 1.10 can crash or loop on damaged global-heap data (variable-length
// strings) and on damaged metadata without checksums. So the Writer stores strings fixed
// length (no global heap), uses the HDF5 1.8 file format (superblock, object headers and
// attributes carry checksums) and adds a Fletcher-32 checksum to every chunk; the Reader
// bounds every size it is told by the file (attribute and dataset sizes against the file
// size) before allocating or reading.
#include <H5Cpp.h>

#include <cstdint>
#include <string>
#include <vector>

namespace fingertrack::io::h5 {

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
  uintmax_t file_bytes() const { return file_bytes_; }

  bool exists(const std::string& path) const;  // a link along every component of the path
  bool has_attribute(const std::string& name) const;

  // Root attributes: a scalar string (fixed or variable length), a number (any integer or
  // float type), a 1-D list of strings (empty for a null or zero-sized dataspace).
  // Fixed-length strings end at the first NUL (or trailing spaces for space padding).
  std::string attr_string(const std::string& name) const;
  double attr_number(const std::string& name) const;
  std::vector<std::string> attr_strings(const std::string& name) const;

  // Shape of a dataset that must exist and hold `elem`; `rank` is checked too, and the
  // values must fit what a file of this size can hold (gzip expands at most ~1032:1).
  std::vector<hsize_t> array_shape(const std::string& path, Elem elem, int rank) const;
  // Reads a whole dataset whose shape must be `expected` (already checked by the caller
  // with array_shape, re-checked here) into `out`.
  void read(const std::string& path, const std::vector<hsize_t>& expected, std::vector<float>* out) const;
  void read(const std::string& path, const std::vector<hsize_t>& expected, std::vector<double>* out) const;
  void read(const std::string& path, const std::vector<hsize_t>& expected, std::vector<uint8_t>* out) const;

 private:
  [[noreturn]] void fail(const std::string& object, const std::string& what) const;
  [[noreturn]] void fail_h5(const std::string& object, const H5::Exception& e) const;
  H5::DataSet open_array(const std::string& path, Elem elem) const;
  std::vector<hsize_t> checked_dims(const std::string& path, const H5::DataSet& ds, Elem elem) const;
  H5::Attribute open_attribute(const std::string& name, H5::DataSpace* space, H5::DataType* type) const;
  // Before the first variable-length string (files of format version 1): checks every
  // global heap collection in the file the way libhdf5 will walk it, since a damaged one
  // makes libhdf5 1.10 loop forever or read out of bounds.
  void check_global_heaps() const;
  void read_raw(const std::string& path, Elem elem, const std::vector<hsize_t>& expected, void* buf,
                size_t count) const;

  std::string file_;
  uintmax_t file_bytes_ = 0;
  mutable bool heaps_checked_ = false;
  ErrorCapture capture_;
  H5::H5File h5_;
};

// Writing: a new file (truncating any previous one at that path). Strings are fixed-length
// UTF-8, NUL-terminated (h5py hands them back as bytes: decode them there).
class Writer {
 public:
  Writer(const std::string& h5_path, const std::string& display_name);
  void group(const std::string& path);
  void attr_string(const std::string& name, const std::string& value);
  void attr_int(const std::string& name, int64_t value);
  void attr_double(const std::string& name, double value);
  void attr_strings(const std::string& name, const std::vector<std::string>& values);
  // Chunked along the first dimension (up to `kChunkFrames` rows), shuffle + gzip +
  // Fletcher-32.
  void array(const std::string& path, const std::vector<hsize_t>& dims, const float* data);
  void array(const std::string& path, const std::vector<hsize_t>& dims, const double* data);
  void array(const std::string& path, const std::vector<hsize_t>& dims, const uint8_t* data);
  void close();

  static constexpr hsize_t kChunkFrames = 1024;
  static constexpr int kGzipLevel = 4;

 private:
  [[noreturn]] void fail_h5(const std::string& object, const H5::Exception& e) const;
  void check_text(const std::string& name, const std::string& value) const;
  void write_raw(const std::string& path, const std::vector<hsize_t>& dims, Elem elem,
                 const void* data);
  std::string display_;
  ErrorCapture capture_;
  H5::H5File h5_;
};

}  // namespace fingertrack::io::h5
