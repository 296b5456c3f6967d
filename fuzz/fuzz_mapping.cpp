// Mapping config (TOML) on arbitrary text, then applied to a fixed recording.
#include <string>

#include "fingertrack/io/mapping.h"
#include "fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace fingertrack;
  const std::string text(reinterpret_cast<const char*>(data), size);
  io::MarkerRecording r;
  r.names = {"hand_top", "thumb_tip", "back_left", "LMIF"};
  r.rate_hz = 10;
  r.resize(2);
  r.set(1, 0, Eigen::Vector3f(1, 2, 3));
  io::MarkerRecording out;
  try {
    out = io::apply_marker_mapping(r, io::parse_mapping(text, "fuzz.toml"), {"hand_top", "thumb_tip"});
  } catch (const core::InputError& e) {
    FT_FUZZ_REQUIRE(e.what()[0] != '\0');
    return 0;
  }
  FT_FUZZ_REQUIRE(out.num_markers() == 2);
  try {
    io::validate_marker_recording(out, "fuzz");
  } catch (const core::InputError&) {
    std::abort();
  }
  return 0;
}
