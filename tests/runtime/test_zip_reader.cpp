// The runtime's zip reader on archives written here (plain and zip64 records, stored and
// compressed entries), on damaged copies, and on a real model file.
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "../../libs/runtime/src/zip_reader.h"
#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/runtime/model_bundle.h"
#include "runtime_test_util.h"
#include "zip_test_writer.h"
#include "test_support.h"

namespace fingertrack::runtime {
namespace {

using detail::crc32;
using detail::ZipReader;
using testing::Item;
using testing::make_zip;

const uint8_t* bytes(const std::string& s) { return reinterpret_cast<const uint8_t*>(s.data()); }

std::string error_reading(const std::string& zip, const std::string& entry) {
  std::string missing;
  const std::string error = fingertrack::testing::error_of([&] {
    const ZipReader r(bytes(zip), zip.size(), "test.zip");
    const auto* e = r.find(entry);
    if (e) r.read(*e);
    else missing = "no entry " + entry;
  });
  return missing.empty() ? error : missing;
}

const std::vector<Item> kItems = {{"arch/version", "3\n"},
                                  {"arch/extra/metadata.json", "{\"a\": 1}"},
                                  {"arch/extra/weights.bin", std::string("\x00\x01\x02\x03\xff", 5)},
                                  {"arch/code/x.py", "not really deflate", 8}};

TEST(ZipReader, ReadsPlainAndZip64Archives) {
  for (bool zip64 : {false, true}) {
    const std::string zip = make_zip(kItems, zip64, zip64 ? "" : "a comment");
    const ZipReader r(bytes(zip), zip.size(), "test.zip");
    ASSERT_EQ(r.entries().size(), 4u) << zip64;
    EXPECT_EQ(r.torch_prefix(), "arch");
    const auto* w = r.find_torch_extra("weights.bin");
    ASSERT_NE(w, nullptr);
    EXPECT_EQ(r.read(*w), kItems[2].data);
    EXPECT_EQ(r.read(*r.find_torch_extra("metadata.json")), kItems[1].data);
    EXPECT_EQ(r.find_torch_extra("missing"), nullptr);
    EXPECT_NE(error_reading(zip, "arch/code/x.py").find("is compressed (method 8)"), std::string::npos);
  }
}

TEST(ZipReader, Crc32KnownValue) {
  const std::string s = "123456789";
  EXPECT_EQ(crc32(bytes(s), s.size()), 0xCBF43926u);
}

TEST(ZipReader, DamageIsANamedInputError) {
  for (bool zip64 : {false, true}) {
    const std::string zip = make_zip(kItems, zip64);
    // A flipped data byte.
    std::string d = zip;
    d[d.find("{\"a\"") + 2] ^= 0x20;
    EXPECT_NE(error_reading(d, "arch/extra/metadata.json").find("is damaged (CRC-32"), std::string::npos);
    // Every truncation, every single-byte change in the end records and the central
    // directory: an InputError or a successful read, never a crash (ASan / UBSan builds and
    // fuzz/fuzz_model_file.cpp go further).
    for (size_t n = 0; n < zip.size(); ++n) error_reading(zip.substr(0, n), "arch/extra/weights.bin");
    const size_t cd = zip.find(std::string("PK\x01\x02", 4));
    ASSERT_NE(cd, std::string::npos);
    for (size_t i = cd; i < zip.size(); ++i)
      for (int v : {0x00, 0xFF, 0x7F}) {
        std::string x = zip;
        x[i] = char(v);
        error_reading(x, "arch/extra/weights.bin");
      }
  }
  // Named problems.
  std::string zip = make_zip(kItems, false);
  EXPECT_NE(error_reading(zip.substr(0, 10), "x").find("too short"), std::string::npos);
  EXPECT_NE(error_reading(std::string(100, 'x'), "x").find("no end-of-central-directory record"),
            std::string::npos);
  std::vector<Item> twice = kItems;
  twice.push_back(kItems[1]);
  EXPECT_NE(error_reading(make_zip(twice, false), "x").find("is listed twice"), std::string::npos);
  // A central directory offset beyond the file.
  std::string far = zip;
  const size_t eocd = far.size() - 22;
  far[eocd + 19] = char(0x7F);
  EXPECT_NE(error_reading(far, "x").find("lies outside the archive"), std::string::npos);
  // Entries outside one folder: no torch prefix.
  const std::string flat = make_zip({{"a/x", "1"}, {"b/y", "2"}}, false);
  EXPECT_EQ(ZipReader(bytes(flat), flat.size(), "flat").torch_prefix(), "");
}

// A model file written by torch: its extra files are stored entries under one folder; the code
// is compressed (listed, not read).
TEST(ZipReader, ReadsWhatTorchWrites) {
  testing::TempDir dir;
  save_model_file(dir.file("m.pt"), testing::random_bundle(3));
  const std::string file = core::read_text_file(dir.file("m.pt"));
  const ZipReader r(bytes(file), file.size(), "m.pt");
  EXPECT_FALSE(r.torch_prefix().empty());
  for (const char* name : {"metadata.json", "weights.bin", "hand_model.toml", "train_config.toml", "dataset.txt"}) {
    const auto* e = r.find_torch_extra(name);
    ASSERT_NE(e, nullptr) << name;
    EXPECT_EQ(e->method, 0) << name;
    EXPECT_NO_THROW(r.read(*e)) << name;
  }
  bool compressed = false;
  for (const auto& e : r.entries()) compressed = compressed || e.method != 0;
  EXPECT_TRUE(compressed) << "torch stores its code compressed (the reader must not need it)";
}

}  // namespace
}  // namespace fingertrack::runtime
