#pragma once
// core::Capability (core/stats/capability.h) as the API's rivet.v1.Capability; shared by rivetd
// and the part report's sample (in rivet_conversion, which both link).
#include "core/stats/capability.h"
#include "rivet/v1/statistics.pb.h"

namespace rivet::api {

// An index that cannot be computed is left unset, never sent as 0.
void ToProto(const core::Capability& capability, rivet::v1::Capability* message);

}  // namespace rivet::api
