# The client library (owns the stub) and rivetctl, one binary with subcommands.
rivet_add_library(rivet_client
  SRCS client.cc
  DEPS rivet_proto)

# Output helpers of rivetctl's commands (tables, CSV, progress, context flags).
rivet_add_library(rivet_cli_support
  SRCS context_flags.cc progress.cc table.cc
  DEPS rivet_proto CLI11::CLI11)

rivet_add_executable(rivetctl
  SRCS main.cc server_commands.cc simulate_command.cc calibrate_command.cc measure_command.cc records_commands.cc
  DEPS rivet_client rivet_cli_support rivet_core rivet_sim rivet_core_image rivet_conversion CLI11::CLI11)
# The software version stamped into calibration records.
target_include_directories(rivetctl PRIVATE ${PROJECT_BINARY_DIR}/server/gen)

rivet_add_test(cli_table_test SRCS table_test.cc DEPS rivet_cli_support)
