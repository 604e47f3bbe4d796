# The API's messages <-> the core's and storage's types: the one translation, shared by rivetd
# (server/) and its clients (clients/). Protobuf only: no gRPC, no database.
rivet_add_library(rivet_api
  SRCS conversion.cc capability_conversion.cc chart_conversion.cc quality_conversion.cc record_conversion.cc
  DEPS rivet_proto rivet_core rivet_storage)
