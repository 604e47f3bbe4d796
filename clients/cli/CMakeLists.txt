# The client library (owns the stub) and rivetctl, one binary with subcommands.
rivet_add_library(rivet_client
  SRCS client.cc
  DEPS rivet_proto)

rivet_add_executable(rivetctl
  SRCS main.cc server_commands.cc
  DEPS rivet_client rivet_core CLI11::CLI11)
