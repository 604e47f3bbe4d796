# The client library (owns the stub) and rivetctl, one binary with subcommands.
rivet_add_library(rivet_client
  SRCS client.cc
  DEPS rivet_proto)

rivet_add_executable(rivetctl
  SRCS main.cc server_commands.cc simulate_command.cc calibrate_command.cc measure_command.cc context_flags.cc
       progress.cc records_commands.cc table.cc
  DEPS rivet_client rivet_core rivet_sim rivet_core_image rivet_conversion CLI11::CLI11)
# The software version stamped into calibration records.
target_include_directories(rivetctl PRIVATE ${PROJECT_BINARY_DIR}/server/gen)
