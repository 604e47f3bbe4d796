// libFuzzer target: the access policy file, ParsePolicy (server/auth/policy.h), which rivetd reads at
// start (--policy). Contract: refused with PolicyError only (a message rivetd prints and exits
// 2 on; any other exception would be an unexplained crash at start), or a policy whose default
// role is not admin (an unlisted certificate never administers) and whose every entry has a
// known kind, a role other than none, and a name within kMaxPolicyNameLength.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "server/auth/policy.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using rivet::server::Role;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  rivet::server::Policy policy;
  try {
    policy = rivet::server::ParsePolicy(text);
  } catch (const rivet::server::PolicyError&) {
    return 0;
  }
  if (policy.default_role < Role::kNone || policy.default_role > Role::kOperator) std::abort();
  for (const rivet::server::PolicyEntry& entry : policy.identities) {
    if (entry.name.empty() || entry.name.size() > rivet::server::kMaxPolicyNameLength) std::abort();
    if (entry.role <= Role::kNone || entry.role > Role::kAdmin) std::abort();
    if (std::string_view(rivet::server::NameKindKey(entry.kind)).empty()) std::abort();
  }
  return 0;
}
