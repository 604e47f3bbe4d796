#pragma once
// Policy files the tests and the fuzz seeds share (server/auth/policy_test.cc, tests/fuzz/fuzz_seeds.cc):
// every kind of identity in one file, and the smallest file there is.
namespace rivet::server::examples {

inline constexpr const char* kPlantPolicy = R"({
  "version": 1,
  "comment": "line 3 heads",
  "default_role": "reader",
  "identities": [
    {"cn": "qa-lead", "role": "admin", "comment": "quality lead"},
    {"email": "inspector@plant.example", "role": "reader"},
    {"dns": "MES-Line3.Plant.Example", "role": "operator"},
    {"uri": "spiffe://plant.example/rivet/mes", "role": "operator"}
  ]
})";

inline constexpr const char* kEmptyPolicy = R"({"version": 1, "default_role": "none", "identities": []})";

}  // namespace rivet::server::examples
