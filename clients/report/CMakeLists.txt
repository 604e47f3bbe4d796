# The part report: the API's messages rendered into one self-contained HTML page (pure; rivetctl
# fetches the messages, the browser test in tests/integration renders the page).
rivet_add_library(rivet_report
  SRCS part_report.cc svg.cc control_chart_svg.cc
  DEPS rivet_proto)

if(RIVET_BUILD_TESTS)
  # A synthetic part and a reader of the page, shared by the unit and the browser tests.
  rivet_add_library(rivet_report_testing
    SRCS sample_report.cc page_probe.cc
    DEPS rivet_report rivet_api rivet_opencv)
  rivet_add_test(report_test SRCS part_report_test.cc DEPS rivet_report_testing)
endif()
