#pragma once
// rivetctl commands of the interim checks (rivet.v1.DeviceCheckService, docs/service.md,
// "Interim checks"):
//   rivetctl verify --device ID FRAME.png [FRAME.png ...]   check the head on its artefact's frames
//   rivetctl verify --device ID --simulated [--frames N]     ... on the simulator's step artefact
//   rivetctl verify-settings --device ID --interval-h H --mpe-um M --artefact ID
//                            --certified-um H --uncertainty-um U [--max-repeatability-um R]
//   rivetctl verify-status --device ID
// verify exits 0 when the check passed and 1 when it failed (it is stored either way);
// verify-status 0 when the device may measure, 1 when the gate refuses it.
#include <CLI/CLI.hpp>

#include <string>

#include "clients/cli/client.h"
#include "rivet/v1/device_check.pb.h"

namespace rivet::client {

void AddVerifyCommands(CLI::App& app, const ClientOptions& connection, int& exit_code);

// The lines the commands print, for the tests.
std::string DeviceCheckText(const rivet::v1::DeviceCheck& check);
std::string DeviceCheckStatusText(const rivet::v1::DeviceCheckStatus& status);

}  // namespace rivet::client
