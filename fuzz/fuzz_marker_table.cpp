// Qualisys TSV and generic CSV readers on the same arbitrary text (the first byte picks
// CSV options); a table that parses must validate and survive a CSV write -> read.
#include <string>

#include "fingertrack/io/marker_table.h"
#include "fuzz_check.h"

namespace {

void check(const fingertrack::io::MarkerRecording& r) {
  using namespace fingertrack;
  try {
    io::validate_marker_recording(r, "fuzz");
  } catch (const core::InputError& e) {
    std::fprintf(stderr, "reader produced an invalid recording: %s\n", e.what());
    std::abort();
  }
  std::string csv;
  try {
    csv = io::marker_csv_to_string(r);
  } catch (const core::InputError&) {
    return;  // names CSV cannot hold
  }
  io::MarkerRecording back;
  try {
    back = io::marker_csv_from_string(csv, "rt.csv");
  } catch (const core::InputError& e) {
    // A single frame or a degenerate time span gives no rate: the only allowed failure.
    FT_FUZZ_REQUIRE(r.num_frames() < 2 || std::string(e.what()).find("frame rate") != std::string::npos);
    return;
  }
  FT_FUZZ_REQUIRE(back.names == r.names);
  FT_FUZZ_REQUIRE(back.visible == r.visible);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace fingertrack;
  if (size == 0) return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  const uint8_t sel = data[0];
  fuzz_guard([&] { check(io::qualisys_tsv_from_string(text, "fuzz.tsv")); });
  io::CsvReadOptions o;
  o.zero_is_missing = sel & 1;
  o.ignore_unknown_columns = sel & 2;
  o.rate_hz = (sel & 4) ? 30.0 : 0.0;
  o.units = (sel & 8) ? "mm" : "m";
  fuzz_guard([&] { check(io::marker_csv_from_string(text, "fuzz.csv", o)); });
  return 0;
}
