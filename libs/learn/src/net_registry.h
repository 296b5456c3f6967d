#pragma once
// The sequence-net kinds of learn, one factory per kind (each in its net_<kind>.cpp).
#include "fingertrack/learn/torch_net.h"

namespace fingertrack::detail {

std::shared_ptr<SequenceNetImpl> make_gru_net(const NetSpec& spec, at::Generator init);
std::shared_ptr<SequenceNetImpl> make_tcn_net(const NetSpec& spec, at::Generator init);

}  // namespace fingertrack::detail
