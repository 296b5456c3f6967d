// Writes seed corpora for the fuzz targets: valid files of every flavour the parsers know.
//   fuzz_make_seeds <out dir> <real recording.tsv> <mapping.toml>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "c3d_test_builder.h"
#include "fingertrack/io/bvh.h"
#include "fingertrack/io/c3d.h"
#include "fingertrack/io/marker_table.h"

namespace fs = std::filesystem;
using namespace fingertrack;

namespace {

void put(const fs::path& p, const std::string& bytes) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << bytes;
}
void put(const fs::path& p, const std::vector<uint8_t>& b) {
  put(p, std::string(b.begin(), b.end()));
}

io::MarkerRecording small_recording(int markers, int frames) {
  io::MarkerRecording r;
  for (int m = 0; m < markers; ++m) r.names.push_back("m" + std::to_string(m));
  r.rate_hz = 100;
  r.resize(frames);
  for (int t = 0; t < frames; ++t)
    for (int m = 0; m < markers; ++m)
      if ((t + m) % 5) r.set(t, m, Eigen::Vector3f(0.1f * m, -0.2f * t, 1.0f));
  return r;
}

const char* kBvh =
    "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 100 0\n"
    "\tCHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation\n"
    "\tJOINT LeftHand\n\t{\n\t\tOFFSET 10 0 -2.5\n\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n"
    "\t\tJOINT LeftHandIndex1\n\t\t{\n\t\t\tOFFSET 8 0.5 0\n\t\t\tCHANNELS 2 Zrotation Xrotation\n"
    "\t\t\tEnd Site\n\t\t\t{\n\t\t\t\tOFFSET 3 0 0\n\t\t\t}\n\t\t}\n\t}\n}\n"
    "MOTION\nFrames: 2\nFrame Time: 0.016667\n"
    "1 2 3 0 0 0 0 0 0 0 0\n10 102 -5 30 -20 10 5 15 -25 40 -10\n";

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::cerr << "usage: fuzz_make_seeds <out dir> <recording.tsv> <mapping.toml>\n";
    return 2;
  }
  const fs::path out = argv[1];
  // C3D: the writer's two storages, and hand-built files for every processor.
  put(out / "c3d/writer_float.c3d", io::c3d_to_bytes(small_recording(3, 4), {}));
  io::C3dWriteOptions io;
  io.storage = io::C3dStorage::kInteger;
  io.units = "m";
  put(out / "c3d/writer_int.c3d", io::c3d_to_bytes(small_recording(2, 3), io));
  int n = 0;
  for (auto proc : {testing::Proc::kIntel, testing::Proc::kDec, testing::Proc::kMips}) {
    for (bool is_float : {true, false}) {
      testing::C3dBuilder b;
      b.proc = proc;
      b.float_storage = is_float;
      b.labels = {"A", "B"};
      b.frames = 2;
      b.analog_channels = n % 2;
      b.analog_samples_per_frame = n % 2 ? 2 : 0;
      b.groups_after_parameters = n % 3 == 0;
      for (int i = 0; i < 4; ++i) b.samples.push_back({10.0 * i, 20, 30, i == 1 ? -1.0 : 16.0});
      put(out / ("c3d/built_" + std::to_string(n++) + ".c3d"), b.build());
    }
  }
  // BVH: a hand skeleton, and the writer's rendering of it.
  put(out / "bvh/hand.bvh", std::string(kBvh));
  put(out / "bvh/written.bvh", io::bvh_to_string(io::bvh_from_string(kBvh, "seed")));
  // Marker tables (the first byte selects CSV options in the fuzz target).
  std::ifstream tsv(argv[2], std::ios::binary);
  std::string line, head;
  for (int i = 0; i < 16 && std::getline(tsv, line); ++i) head += line + "\n";
  if (head.empty()) {
    std::cerr << "cannot read " << argv[2] << "\n";
    return 1;
  }
  put(out / "marker_table/qualisys_head.tsv", std::string(1, '\0') + head);
  put(out / "marker_table/written.csv", std::string(1, '\0') + io::marker_csv_to_string(small_recording(3, 5)));
  put(out / "marker_table/semicolon.csv", std::string(1, '\x08') + "Frame;Time;a_x;a_y;a_z\n1;0;1;2;3\n2;0.1;;2;3\n");
  // Mapping configs.
  std::ifstream map(argv[3], std::ios::binary);
  std::stringstream ms;
  ms << map.rdbuf();
  put(out / "mapping/qualisys.toml", ms.str());
  put(out / "mapping/small.toml", std::string("[markers]\nLMIF = \"hand_top\"\nthumb_tip = \"thumb_tip\"\n"
                                              "ignore = [\"back_*\", \"hand_*\"]\n[glove]\nA = \"B\"\n"));
  std::cout << "seeds written to " << out << "\n";
  return 0;
}
