// C3D reader on arbitrary bytes; a file that parses must validate and survive a write ->
// read round trip with the same names and visibility.
#include "fingertrack/io/c3d.h"
#include "fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace fingertrack;
  io::C3dRecording r;
  try {
    r = io::c3d_from_bytes(data, size, "fuzz.c3d");
  } catch (const core::InputError& e) {
    FT_FUZZ_REQUIRE(e.what()[0] != '\0');
    return 0;
  }
  try {
    io::validate_marker_recording(r.markers, "fuzz");
  } catch (const core::InputError& e) {
    std::fprintf(stderr, "reader produced an invalid recording: %s\n", e.what());
    std::abort();
  }
  FT_FUZZ_REQUIRE(r.info.residual_m.size() == r.markers.visible.size());
  std::vector<uint8_t> out;
  try {
    out = io::c3d_to_bytes(r.markers, {});
  } catch (const core::InputError&) {
    return 0;  // e.g. coordinates too large for millimetres
  }
  const io::C3dRecording back = io::c3d_from_bytes(out.data(), out.size(), "rt.c3d");  // must not throw
  FT_FUZZ_REQUIRE(back.markers.names == r.markers.names);
  FT_FUZZ_REQUIRE(back.markers.visible == r.markers.visible);
  return 0;
}
