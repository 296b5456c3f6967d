#include "hdf5_util.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "fingertrack/core/error.h"

namespace fingertrack::io::h5 {
namespace {

herr_t keep_innermost(unsigned, const H5E_error2_t* err, void* data) {
  // Walking downward, the last entry visited is where the error was first detected.
  auto* out = static_cast<std::string*>(data);
  if (err->desc && *err->desc) {
    *out = err->desc;
  } else {
    char buf[256] = {0};
    if (H5Eget_msg(err->min_num, nullptr, buf, sizeof buf) > 0) *out = buf;
  }
  return 0;
}

// What the file holds, in numpy-like words, for messages.
std::string describe(const H5::DataType& t) {
  switch (t.getClass()) {
    case H5T_FLOAT: return "float" + std::to_string(8 * t.getSize());
    case H5T_INTEGER: {
      const bool is_signed = H5Tget_sign(t.getId()) != H5T_SGN_NONE;
      return std::string(is_signed ? "int" : "uint") + std::to_string(8 * t.getSize());
    }
    case H5T_STRING: return "string";
    case H5T_COMPOUND: return "compound";
    case H5T_ENUM: return "enum";
    case H5T_ARRAY: return "array";
    case H5T_VLEN: return "variable-length sequence";
    default: return "an unsupported type";
  }
}

bool matches(const H5::DataType& t, Elem e) {
  switch (e) {
    case Elem::kFloat32: return t.getClass() == H5T_FLOAT && t.getSize() == 4;
    case Elem::kFloat64: return t.getClass() == H5T_FLOAT && t.getSize() == 8;
    case Elem::kUInt8:
      return t.getClass() == H5T_INTEGER && t.getSize() == 1 &&
             H5Tget_sign(t.getId()) == H5T_SGN_NONE;
  }
  return false;
}

const H5::PredType& mem_type(Elem e) {
  switch (e) {
    case Elem::kFloat32: return H5::PredType::NATIVE_FLOAT;
    case Elem::kFloat64: return H5::PredType::NATIVE_DOUBLE;
    case Elem::kUInt8: break;
  }
  return H5::PredType::NATIVE_UINT8;
}

const H5::PredType& file_type(Elem e) {
  switch (e) {
    case Elem::kFloat32: return H5::PredType::IEEE_F32LE;
    case Elem::kFloat64: return H5::PredType::IEEE_F64LE;
    case Elem::kUInt8: break;
  }
  return H5::PredType::STD_U8LE;
}

std::vector<hsize_t> dims_of(const H5::DataSpace& space) {
  const int rank = space.getSimpleExtentNdims();
  std::vector<hsize_t> dims(size_t(std::max(rank, 0)));
  if (rank > 0) space.getSimpleExtentDims(dims.data());
  return dims;
}

// Fixed length, `len` bytes plus the NUL: no global heap (see the header).
H5::StrType fixed_string_type(size_t len) {
  H5::StrType t(H5::PredType::C_S1, len + 1);
  t.setCset(H5T_CSET_UTF8);
  t.setStrpad(H5T_STR_NULLTERM);
  return t;
}

// One fixed-length string of `len` bytes, as any padding rule stores it.
std::string decode_fixed(const char* p, size_t len, H5T_str_t pad) {
  std::string s(p, std::find(p, p + len, '\0'));
  if (pad == H5T_STR_SPACEPAD) s.erase(s.find_last_not_of(' ') + 1);
  return s;
}

// gzip stores at most ~1032 bytes of values per byte of file; anything claiming more than
// this (plus a little room for small fill-value datasets) comes from damaged metadata.
constexpr uintmax_t kMaxExpansion = 1100;
constexpr uintmax_t kSlackBytes = uintmax_t(1) << 20;
constexpr int kMaxRank = 32;  // H5S_MAX_RANK

}  // namespace

ErrorCapture::ErrorCapture() {
  H5::Exception::dontPrint();
  H5Eget_auto2(H5E_DEFAULT, &old_func_, &old_data_);
  H5Eset_auto2(H5E_DEFAULT, &ErrorCapture::on_error, this);
}

ErrorCapture::~ErrorCapture() { H5Eset_auto2(H5E_DEFAULT, old_func_, old_data_); }

herr_t ErrorCapture::on_error(hid_t stack, void* self) {
  auto* me = static_cast<ErrorCapture*>(self);
  me->last_.clear();
  H5Ewalk2(stack, H5E_WALK_DOWNWARD, &keep_innermost, &me->last_);
  return 0;
}

std::string ErrorCapture::reason(const H5::Exception& e) const {
  if (!last_.empty()) return last_;
  return e.getFuncName() + ": " + e.getDetailMsg();
}

const char* to_string(Elem e) {
  switch (e) {
    case Elem::kFloat32: return "float32";
    case Elem::kFloat64: return "float64";
    case Elem::kUInt8: return "uint8";
  }
  return "?";
}

std::string shape_string(const std::vector<hsize_t>& dims) {
  std::ostringstream os;
  os << "[";
  for (size_t i = 0; i < dims.size(); ++i) os << (i ? ", " : "") << dims[i];
  os << "]";
  return os.str();
}

// ---------------------------------------------------------------------------------------
// Reader

Reader::Reader(const std::string& file) : file_(file) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(file, ec)) fail("", "file not found");
  if (fs::is_directory(file, ec)) fail("", "is a directory, expected an HDF5 session file");
  file_bytes_ = fs::file_size(file, ec);
  if (ec) fail("", "cannot read the file size (" + ec.message() + ")");
  const htri_t is_h5 = H5Fis_hdf5(file.c_str());
  if (is_h5 <= 0) {
    const std::string why = capture_.last();
    fail("", "not an HDF5 file" + (why.empty() ? std::string() : " (" + why + ")"));
  }
  try {
    h5_.openFile(file, H5F_ACC_RDONLY);
  } catch (const H5::Exception& e) {
    fail("", "cannot open as HDF5, the file may be truncated or corrupt (" + capture_.reason(e) + ")");
  }
}

void Reader::fail(const std::string& object, const std::string& what) const {
  throw core::InputError(file_, object.empty() ? what : object + ": " + what);
}

void Reader::fail_h5(const std::string& object, const H5::Exception& e) const {
  fail(object, "HDF5 cannot read it, the file may be truncated or corrupt (" + capture_.reason(e) + ")");
}

bool Reader::exists(const std::string& path) const {
  FT_ASSERT(!path.empty() && path[0] == '/', "HDF5 paths here are absolute: ", path);
  size_t pos = 1;
  while (true) {
    const size_t next = path.find('/', pos);
    const std::string prefix = path.substr(0, next);
    const htri_t found = H5Lexists(h5_.getId(), prefix.c_str(), H5P_DEFAULT);
    if (found < 0) capture_.clear();  // e.g. a component is a dataset: just "not there"
    if (found <= 0) return false;
    if (next == std::string::npos) return true;
    pos = next + 1;
  }
}

bool Reader::has_attribute(const std::string& name) const {
  try {
    return h5_.attrExists(name);
  } catch (const H5::Exception& e) {
    fail_h5("attribute " + name, e);
  }
}

H5::Attribute Reader::open_attribute(const std::string& name, H5::DataSpace* space,
                                     H5::DataType* type) const {
  const std::string object = "attribute " + name;
  if (!has_attribute(name)) fail(object, "is missing");
  try {
    H5::Attribute a = h5_.openAttribute(name);
    *space = a.getSpace();
    *type = a.getDataType();
    // Attribute values are stored whole in the file: a bigger claim is damage.
    const int rank = space->getSimpleExtentNdims();
    const hssize_t n = space->getSimpleExtentNpoints();
    const size_t elem = std::max<size_t>(type->getSize(), 1);
    if (rank < 0 || rank > kMaxRank || n < 0 || uintmax_t(n) > file_bytes_ / elem)
      fail(object, "claims more data than the file holds, the file may be truncated or corrupt");
    return a;
  } catch (const H5::Exception& e) {
    fail_h5(object, e);
  }
}

namespace {

uint64_t little_endian(const unsigned char* p, int bytes) {
  uint64_t v = 0;
  for (int i = bytes - 1; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

// One collection (HDF5 file format spec, "Global Heap"; 8-byte lengths, as every writer
// uses by default) at `c`, `avail` bytes to the end of the file: "" when libhdf5's walk
// over it (H5HG__cache_heap_deserialize) ends exactly at its end, else what is wrong.
std::string check_collection(const unsigned char* c, uintmax_t avail) {
  constexpr uint64_t kHeader = 16, kObjectHeader = 16, kMinSize = 4096;
  const uint64_t size = little_endian(c + 8, 8);
  if (size < kMinSize || size > avail) return "collection size " + std::to_string(size);
  std::vector<bool> seen(65536, false);
  uint64_t p = kHeader;
  while (p < size) {
    if (p + kObjectHeader > size) return "";  // a tail too small for an object: free space
    const unsigned idx = unsigned(little_endian(c + p, 2));
    const uint64_t obj = little_endian(c + p + 8, 8);
    if (obj > size) return "object size " + std::to_string(obj);
    // Object 0 (free space) counts its own header; the others are padded to 8 bytes.
    const uint64_t need = idx == 0 ? obj : kObjectHeader + ((obj + 7) / 8) * 8;
    if (need == 0 || need > size - p) return "object " + std::to_string(idx) + " overruns the collection";
    if (idx != 0 && seen[idx]) return "object " + std::to_string(idx) + " appears twice";
    seen[idx] = true;
    p += need;
  }
  return "";
}

}  // namespace

void Reader::check_global_heaps() const {
  if (heaps_checked_ || file_bytes_ < 16) return;
  // Mapped, not read: a version 1 file may be large.
  const int fd = open(file_.c_str(), O_RDONLY);
  if (fd < 0) fail("", "cannot open the file");
  void* map = mmap(nullptr, size_t(file_bytes_), PROT_READ, MAP_PRIVATE, fd, 0);
  close(fd);
  if (map == MAP_FAILED) fail("", "cannot map the file");
  const auto* bytes = static_cast<const unsigned char*>(map);
  const size_t n = size_t(file_bytes_);
  static const unsigned char kSig[8] = {'G', 'C', 'O', 'L', 1, 0, 0, 0};  // signature, version 1
  std::string why;
  size_t at = 0;
  for (; at + 16 <= n; ++at) {
    at = size_t(std::search(bytes + at, bytes + n, kSig, kSig + 8) - bytes);
    if (at + 16 > n) break;
    why = check_collection(bytes + at, n - at);
    if (!why.empty()) break;
  }
  munmap(map, n);
  if (!why.empty())
    fail("", "the global heap at byte " + std::to_string(at) +
                 " (variable-length strings of a format version 1 file) is damaged: " + why);
  heaps_checked_ = true;
}

std::string Reader::attr_string(const std::string& name) const {
  const std::string object = "attribute " + name;
  H5::DataSpace space;
  H5::DataType t;
  H5::Attribute a = open_attribute(name, &space, &t);
  try {
    if (t.getClass() != H5T_STRING) fail(object, "expected a string, found " + describe(t));
    if (space.getSimpleExtentNpoints() != 1)
      fail(object, "expected a single string, found " +
                       std::to_string(space.getSimpleExtentNpoints()) + " values");
    H5::StrType ft = a.getStrType();
    if (ft.isVariableStr()) {
      check_global_heaps();
      std::string value;  // format version 1
      a.read(ft, value);
      return value;
    }
    std::vector<char> buf(ft.getSize());
    a.read(ft, buf.data());
    return decode_fixed(buf.data(), buf.size(), ft.getStrpad());
  } catch (const H5::Exception& e) {
    fail_h5(object, e);
  }
}

double Reader::attr_number(const std::string& name) const {
  const std::string object = "attribute " + name;
  H5::DataSpace space;
  H5::DataType t;
  H5::Attribute a = open_attribute(name, &space, &t);
  try {
    if (t.getClass() != H5T_INTEGER && t.getClass() != H5T_FLOAT)
      fail(object, "expected a number, found " + describe(t));
    if (space.getSimpleExtentNpoints() != 1)
      fail(object, "expected a single number, found " +
                       std::to_string(space.getSimpleExtentNpoints()) + " values");
    double value = 0.0;
    a.read(H5::PredType::NATIVE_DOUBLE, &value);
    return value;
  } catch (const H5::Exception& e) {
    fail_h5(object, e);
  }
}

std::vector<std::string> Reader::attr_strings(const std::string& name) const {
  const std::string object = "attribute " + name;
  H5::DataSpace space;
  H5::DataType t;
  H5::Attribute a = open_attribute(name, &space, &t);
  try {
    if (t.getClass() != H5T_STRING) fail(object, "expected a list of strings, found " + describe(t));
    if (space.getSimpleExtentType() == H5S_NULL) return {};
    if (space.getSimpleExtentNdims() != 1)
      fail(object, "expected a 1-D list of strings, found rank " +
                       std::to_string(space.getSimpleExtentNdims()));
    const size_t n = size_t(space.getSimpleExtentNpoints());
    std::vector<std::string> out;
    out.reserve(n);
    if (n == 0) return out;
    H5::StrType ft = a.getStrType();
    if (ft.isVariableStr()) {  // format version 1
      check_global_heaps();
      H5::StrType mt(H5::PredType::C_S1, H5T_VARIABLE);
      mt.setCset(ft.getCset());
      std::vector<char*> ptrs(n, nullptr);
      a.read(mt, ptrs.data());
      for (char* p : ptrs) out.emplace_back(p ? p : "");
      H5Dvlen_reclaim(mt.getId(), space.getId(), H5P_DEFAULT, ptrs.data());
    } else {
      const size_t len = ft.getSize();
      std::vector<char> buf(n * len);
      a.read(ft, buf.data());
      for (size_t i = 0; i < n; ++i) out.push_back(decode_fixed(buf.data() + i * len, len, ft.getStrpad()));
    }
    return out;
  } catch (const H5::Exception& e) {
    fail_h5(object, e);
  }
}

H5::DataSet Reader::open_array(const std::string& path, Elem elem) const {
  const std::string object = "dataset " + path;
  if (!exists(path)) {
    // Name the first missing component: a missing group says more than a missing dataset.
    const size_t slash = path.rfind('/');
    const std::string parent = path.substr(0, slash);
    if (slash > 0 && !exists(parent)) fail("group " + parent, "is missing (needed for " + path + ")");
    fail(object, "is missing");
  }
  try {
    if (h5_.childObjType(path) != H5O_TYPE_DATASET) fail(object, "is not a dataset");
    H5::DataSet ds = h5_.openDataSet(path);
    H5::DataType t = ds.getDataType();
    if (!matches(t, elem))
      fail(object, std::string("expected ") + to_string(elem) + ", found " + describe(t));
    return ds;
  } catch (const H5::Exception& e) {
    fail_h5(object, e);
  }
}

std::vector<hsize_t> Reader::checked_dims(const std::string& path, const H5::DataSet& ds, Elem elem) const {
  const H5::DataSpace space = ds.getSpace();
  const int rank = space.getSimpleExtentNdims();
  if (rank < 0 || rank > kMaxRank) fail("dataset " + path, "has rank " + std::to_string(rank));
  const std::vector<hsize_t> dims = dims_of(space);
  // Overflow-safe: each factor is checked against the bound before multiplying.
  const uintmax_t limit = kMaxExpansion * file_bytes_ + kSlackBytes;
  uintmax_t bytes = H5Tget_size(mem_type(elem).getId());
  for (hsize_t d : dims) {
    if (d != 0 && bytes > limit / d)
      fail("dataset " + path, "has shape " + shape_string(dims) +
                                  ", more values than a file of " + std::to_string(file_bytes_) +
                                  " bytes can hold; the file may be truncated or corrupt");
    bytes *= d;
  }
  return dims;
}

std::vector<hsize_t> Reader::array_shape(const std::string& path, Elem elem, int rank) const {
  H5::DataSet ds = open_array(path, elem);
  try {
    const std::vector<hsize_t> dims = checked_dims(path, ds, elem);
    if (int(dims.size()) != rank)
      fail("dataset " + path, "has shape " + shape_string(dims) + ", expected " +
                                  std::to_string(rank) + " dimensions");
    return dims;
  } catch (const H5::Exception& e) {
    fail_h5("dataset " + path, e);
  }
}

void Reader::read_raw(const std::string& path, Elem elem, const std::vector<hsize_t>& expected,
                      void* buf, size_t count) const {
  H5::DataSet ds = open_array(path, elem);
  try {
    const std::vector<hsize_t> dims = checked_dims(path, ds, elem);
    if (dims != expected)
      fail("dataset " + path, "has shape " + shape_string(dims) + ", expected " + shape_string(expected));
    if (count > 0) ds.read(buf, mem_type(elem));
  } catch (const H5::Exception& e) {
    fail_h5("dataset " + path, e);
  }
}

namespace {
size_t element_count(const std::vector<hsize_t>& dims) {
  size_t n = 1;
  for (hsize_t d : dims) n *= size_t(d);
  return n;
}
}  // namespace

void Reader::read(const std::string& path, const std::vector<hsize_t>& expected,
                  std::vector<float>* out) const {
  out->resize(element_count(expected));
  read_raw(path, Elem::kFloat32, expected, out->data(), out->size());
}
void Reader::read(const std::string& path, const std::vector<hsize_t>& expected,
                  std::vector<double>* out) const {
  out->resize(element_count(expected));
  read_raw(path, Elem::kFloat64, expected, out->data(), out->size());
}
void Reader::read(const std::string& path, const std::vector<hsize_t>& expected,
                  std::vector<uint8_t>* out) const {
  out->resize(element_count(expected));
  read_raw(path, Elem::kUInt8, expected, out->data(), out->size());
}

// ---------------------------------------------------------------------------------------
// Writer

Writer::Writer(const std::string& h5_path, const std::string& display_name) : display_(display_name) {
  try {
    // The 1.8 format: checksummed superblock, object headers and attributes, still read by
    // HDF5 1.8 and later.
    H5::FileAccPropList fapl;
    fapl.setLibverBounds(H5F_LIBVER_V18, H5F_LIBVER_V18);
    // No times in the root group's (version 2) object header: same session, same bytes.
    H5::FileCreatPropList fcpl;
    H5Pset_obj_track_times(fcpl.getId(), false);
    h5_ = H5::H5File(h5_path, H5F_ACC_TRUNC, fcpl, fapl);
  } catch (const H5::Exception& e) {
    throw core::InputError(display_, "cannot create the file (" + capture_.reason(e) + ")");
  }
}

void Writer::fail_h5(const std::string& object, const H5::Exception& e) const {
  throw core::InputError(display_, "writing " + object + " failed (" + capture_.reason(e) + ")");
}

void Writer::group(const std::string& path) {
  try {
    // No modification times in the file: the same session must give the same bytes.
    const hid_t gcpl = H5Pcreate(H5P_GROUP_CREATE);
    H5Pset_obj_track_times(gcpl, false);
    const hid_t g = H5Gcreate2(h5_.getId(), path.c_str(), H5P_DEFAULT, gcpl, H5P_DEFAULT);
    H5Pclose(gcpl);
    if (g < 0) throw core::InputError(display_, "writing group " + path + " failed");
    H5Gclose(g);
  } catch (const H5::Exception& e) {
    fail_h5("group " + path, e);
  }
}

void Writer::check_text(const std::string& name, const std::string& value) const {
  if (value.find('\0') != std::string::npos)
    throw core::InputError(display_, "attribute " + name + " holds a NUL byte, which HDF5 strings cannot keep");
}

void Writer::attr_string(const std::string& name, const std::string& value) {
  check_text(name, value);
  try {
    const H5::StrType t = fixed_string_type(value.size());
    H5::Attribute a = h5_.createAttribute(name, t, H5::DataSpace(H5S_SCALAR));
    std::vector<char> buf(value.begin(), value.end());
    buf.push_back('\0');
    a.write(t, buf.data());
  } catch (const H5::Exception& e) {
    fail_h5("attribute " + name, e);
  }
}

void Writer::attr_int(const std::string& name, int64_t value) {
  try {
    H5::Attribute a = h5_.createAttribute(name, H5::PredType::STD_I64LE, H5::DataSpace(H5S_SCALAR));
    a.write(H5::PredType::NATIVE_INT64, &value);
  } catch (const H5::Exception& e) {
    fail_h5("attribute " + name, e);
  }
}

void Writer::attr_double(const std::string& name, double value) {
  try {
    H5::Attribute a = h5_.createAttribute(name, H5::PredType::IEEE_F64LE, H5::DataSpace(H5S_SCALAR));
    a.write(H5::PredType::NATIVE_DOUBLE, &value);
  } catch (const H5::Exception& e) {
    fail_h5("attribute " + name, e);
  }
}

void Writer::attr_strings(const std::string& name, const std::vector<std::string>& values) {
  size_t len = 0;
  for (const auto& v : values) {
    check_text(name, v);
    len = std::max(len, v.size());
  }
  try {
    const H5::StrType t = fixed_string_type(len);
    const hsize_t n = values.size();
    H5::Attribute a = h5_.createAttribute(name, t, H5::DataSpace(1, &n));
    if (n == 0) return;
    std::vector<char> buf(values.size() * (len + 1), '\0');
    for (size_t i = 0; i < values.size(); ++i) std::copy(values[i].begin(), values[i].end(), &buf[i * (len + 1)]);
    a.write(t, buf.data());
  } catch (const H5::Exception& e) {
    fail_h5("attribute " + name, e);
  }
}

void Writer::write_raw(const std::string& path, const std::vector<hsize_t>& dims, Elem elem,
                       const void* data) {
  try {
    H5::DSetCreatPropList props;
    H5Pset_obj_track_times(props.getId(), false);  // same session, same bytes
    const bool empty = std::find(dims.begin(), dims.end(), hsize_t(0)) != dims.end();
    if (!empty) {
      // Whole frames per chunk: readers take frame ranges; shuffle makes gzip bite on floats.
      std::vector<hsize_t> chunk = dims;
      chunk[0] = std::min(chunk[0], kChunkFrames);
      props.setChunk(int(chunk.size()), chunk.data());
      props.setShuffle();
      props.setDeflate(kGzipLevel);
      props.setFletcher32();  // last: checks the stored bytes before gzip sees them
    }
    H5::DataSpace space(int(dims.size()), dims.data());
    H5::DataSet ds = h5_.createDataSet(path, file_type(elem), space, props);
    if (!empty) ds.write(data, mem_type(elem));
  } catch (const H5::Exception& e) {
    fail_h5("dataset " + path, e);
  }
}

void Writer::array(const std::string& path, const std::vector<hsize_t>& dims, const float* data) {
  write_raw(path, dims, Elem::kFloat32, data);
}
void Writer::array(const std::string& path, const std::vector<hsize_t>& dims, const double* data) {
  write_raw(path, dims, Elem::kFloat64, data);
}
void Writer::array(const std::string& path, const std::vector<hsize_t>& dims, const uint8_t* data) {
  write_raw(path, dims, Elem::kUInt8, data);
}

void Writer::close() {
  try {
    h5_.close();
  } catch (const H5::Exception& e) {
    fail_h5("the file (closing)", e);
  }
}

}  // namespace fingertrack::io::h5
