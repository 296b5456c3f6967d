// BVH reader on arbitrary text; a file that parses must validate, and what the writer
// makes of it must parse again with the same skeleton.
#include <string>

#include "fingertrack/io/bvh.h"
#include "fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace fingertrack;
  const std::string text(reinterpret_cast<const char*>(data), size);
  io::GloveRecording g;
  try {
    g = io::bvh_from_string(text, "fuzz.bvh");
  } catch (const core::InputError& e) {
    FT_FUZZ_REQUIRE(e.what()[0] != '\0');
    return 0;
  }
  try {
    io::validate_glove_recording(g, "fuzz");
  } catch (const core::InputError& e) {
    std::fprintf(stderr, "reader produced an invalid recording: %s\n", e.what());
    std::abort();
  }
  std::string out;
  try {
    out = io::bvh_to_string(g);
  } catch (const core::InputError&) {
    return 0;  // e.g. a joint name BVH cannot store again
  }
  const io::GloveRecording back = io::bvh_from_string(out, "rt.bvh");  // must not throw
  FT_FUZZ_REQUIRE(back.joint_names() == g.joint_names());
  FT_FUZZ_REQUIRE(back.num_frames() == g.num_frames());
  return 0;
}
