// The runtime's model-file reader (zip archive + metadata.json + weights.bin) on arbitrary
// bytes: InputError or a bundle that validated and whose networks run one step within their
// buffers; and the zip reader alone, reading every stored entry it lists.
#include <vector>

#include "../libs/runtime/src/zip_reader.h"
#include "fingertrack/runtime/model_bundle.h"
#include "fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace fingertrack;
  fuzz_guard([&] {
    const runtime::ModelBundle b = runtime::load_model_bytes(data, size, "fuzz.pt");
    FT_FUZZ_REQUIRE(b.num_markers() >= 3 && b.template_H.cols() == b.num_markers());
    std::vector<float> in(size_t(b.marker_net_inputs()), 0.01f), out(size_t(3 * b.num_markers()));
    std::vector<float> state(size_t(b.marker_state_size()), 0.0f), scratch(size_t(runtime::marker_net_scratch_size(b)));
    runtime::marker_net_step(b, in.data(), state.data(), out.data(), state.data(), scratch.data());
    if (b.has_joints()) {
      const Eigen::VectorXf y = runtime::mlp_forward(b.joint_net, b.joint_norm, Eigen::VectorXf::Zero(3 * b.num_markers()));
      FT_FUZZ_REQUIRE(y.size() == b.num_joints());
    }
  });
  fuzz_guard([&] {
    const runtime::detail::ZipReader z(data, size, "fuzz.zip");
    for (const runtime::detail::ZipEntry& e : z.entries())
      if (e.method == 0) {
        const std::string_view v = z.read(e);
        FT_FUZZ_REQUIRE(v.size() == e.size);
      }
  });
  return 0;
}
