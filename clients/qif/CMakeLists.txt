# QIF 3.0 export: the API's messages written as QIF Results and Statistics documents (pure;
# rivetctl export fetches the messages). The test validates what it writes with xmllint
# (libxml2-utils) against the QIF 3.0 schemas vendored in third_party/qif3.
rivet_add_library(rivet_qif
  SRCS qif_export.cc
  DEPS rivet_proto rivet_report rivet_core_util rivet_core_stats)

if(RIVET_BUILD_TESTS)
  # The XSD validation, shared with the integration test of rivetctl export.
  rivet_add_library(rivet_qif_testing SRCS qif_validation.cc DEPS rivet_build_options rivet_core_stats)
  target_compile_definitions(rivet_qif_testing PRIVATE
    RIVET_QIF_SCHEMA_DIR="${PROJECT_SOURCE_DIR}/third_party/qif3")
  rivet_add_test(qif_test SRCS qif_export_test.cc DEPS rivet_qif rivet_qif_testing)
endif()
