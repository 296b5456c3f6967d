// The registry of sequence-net kinds: one row per kind.
#include "net_registry.h"

#include "fingertrack/core/error.h"

namespace fingertrack {

std::shared_ptr<SequenceNetImpl> make_sequence_net(const NetSpec& spec, at::Generator init) {
  switch (spec.kind) {
    case NetKind::kGru: return detail::make_gru_net(spec, std::move(init));
    case NetKind::kTcn: return detail::make_tcn_net(spec, std::move(init));
    case NetKind::kMlp: break;
  }
  FT_ASSERT(false, "make_sequence_net: ", to_string(spec.kind), " is not a sequence kind");
  return nullptr;
}

}  // namespace fingertrack
