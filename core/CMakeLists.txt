# The measurement core: pure C++ on OpenCV and Eigen. It never sees gRPC or SQLite.
# (libcrypto for SHA-256, libdeflate and libpng for reading frames, zstd for archived ones and
# nlohmann-json for records are its only other, leaf, dependencies.)
rivet_add_library(rivet_core_util
  SRCS util/memory_policy.cc util/sha256.cc
  DEPS OpenSSL::Crypto)

rivet_add_library(rivet_core_image
  SRCS image/frame.cc image/png_reader.cc image/pixels.cc image/pixel_archive.cc image/block_means.cc
       image/row_conversion.cc
  DEPS rivet_core_util rivet_opencv PNG::PNG nlohmann_json::nlohmann_json
  PRIVATE_DEPS PkgConfig::ZSTD PkgConfig::LIBDEFLATE)

# Everything the measurement core offers, as one target for the server and the clients.
add_library(rivet_core INTERFACE)
target_link_libraries(rivet_core INTERFACE rivet_core_image rivet_core_util)

add_subdirectory(sim)

rivet_add_test(core_util_test SRCS util/error_test.cc util/sha256_test.cc util/json_reader_test.cc util/select_test.cc
  DEPS rivet_core_util)
rivet_add_test(core_image_test SRCS image/frame_test.cc image/pixels_test.cc image/block_means_test.cc
  DEPS rivet_core_image)
# PNG intake: the fast reader, libpng and OpenCV's decoder side by side, and libdeflate's and
# zlib's inflate alone of the same streams.
rivet_add_benchmark(decode_bench SRCS image/decode_bench.cc
  DEPS rivet_core_image rivet_sim rivet_benchmark_main PkgConfig::LIBDEFLATE ZLIB::ZLIB)

# The calibration record and its JSON (what a calibration file and a stored one read through),
# apart from the procedure that makes one: the calibration parsers' fuzz targets need only this.
rivet_add_library(rivet_core_calibration_record
  SRCS calibration/calibration.cc calibration/lens.cc
  DEPS rivet_core_image rivet_core_util Eigen3::Eigen nlohmann_json::nlohmann_json)

# Channel separation (core/image/channels.h) is an image stage, but it unmixes with the
# calibration record's crosstalk, and the record links rivet_core_image (it checks its frame size
# with FrameFormat): inside rivet_core_image it would close a cycle. So it is a target of its own on both,
# and rivet_core_image stays free of the calibration.
rivet_add_library(rivet_core_channels
  SRCS image/channels.cc
  DEPS rivet_core_calibration_record rivet_core_image rivet_opencv)
target_link_libraries(rivet_core INTERFACE rivet_core_channels)

rivet_add_library(rivet_core_calibration
  SRCS calibration/lattice.cc calibration/pillars.cc calibration/lens_estimate.cc calibration/calibrate.cc
  DEPS rivet_core_calibration_record rivet_core_grid rivet_core_crossings rivet_core_image rivet_core_util
       Eigen3::Eigen nlohmann_json::nlohmann_json)
target_link_libraries(rivet_core INTERFACE rivet_core_calibration)

rivet_add_library(rivet_core_crossings
  SRCS crossings/crossings.cc crossings/levels.cc
  DEPS rivet_core_calibration_record rivet_core_image Eigen3::Eigen)
target_link_libraries(rivet_core INTERFACE rivet_core_crossings)

rivet_add_library(rivet_core_grid
  SRCS grid/grid.cc grid/head_rim.cc grid/skin_reference.cc
  DEPS rivet_core_crossings Eigen3::Eigen)
target_link_libraries(rivet_core INTERFACE rivet_core_grid)

# The result types and their names: what storage and the API depend on.
rivet_add_library(rivet_core_measurement
  SRCS measurement.cc
  DEPS rivet_core_util)
target_link_libraries(rivet_core INTERFACE rivet_core_measurement)

# The decision rule of a value against its limits (ISO 14253-1 or simple), in one place: the
# verdict of a measurement and the status of every exported characteristic come from it.
rivet_add_library(rivet_core_conformity
  SRCS conformity/conformity.cc
  DEPS rivet_core_measurement)
target_link_libraries(rivet_core INTERFACE rivet_core_conformity)
rivet_add_test(core_conformity_test SRCS conformity/conformity_test.cc DEPS rivet_core_conformity)

rivet_add_library(rivet_core_height
  SRCS height/heights.cc height/head_fit.cc height/fusion.cc height/verification.cc height/uncertainty.cc height/verdict.cc
  DEPS rivet_core_grid rivet_core_conformity rivet_core_measurement rivet_opencv Eigen3::Eigen)
target_link_libraries(rivet_core INTERFACE rivet_core_height)

rivet_add_library(rivet_core_pipeline
  SRCS pipeline.cc
  DEPS rivet_core_channels rivet_core_height rivet_core_grid rivet_core_measurement Eigen3::Eigen)
target_link_libraries(rivet_core INTERFACE rivet_core_pipeline)

rivet_add_library(rivet_core_overlay
  SRCS overlay/overlay.cc
  DEPS rivet_core_pipeline rivet_opencv)
target_link_libraries(rivet_core INTERFACE rivet_core_overlay)
rivet_add_test(core_calibration_test SRCS calibration/calibration_test.cc DEPS rivet_core_calibration rivet_sim)
rivet_add_test(core_crossings_test SRCS crossings/crossings_test.cc DEPS rivet_core_channels rivet_core_crossings rivet_sim_support)
rivet_add_test(core_grid_test SRCS grid/grid_test.cc DEPS rivet_core_grid rivet_opencv)
rivet_add_test(core_head_rim_test SRCS grid/head_rim_test.cc DEPS rivet_core_grid rivet_opencv)
rivet_add_test(core_levels_test SRCS crossings/levels_test.cc DEPS rivet_core_crossings rivet_core_channels rivet_sim_support)
rivet_add_test(core_height_test SRCS height/height_test.cc DEPS rivet_core_height)
rivet_add_test(core_pipeline_test SRCS pipeline_test.cc DEPS rivet_core_pipeline rivet_sim_support TIMEOUT 600)
# Issue 10: the same rivet at other pattern offsets and LED powers than the calibration flat's
# gives the same mean height. Fails until the core fits the lattice per frame (expected).
rivet_add_test(core_invariance_test SRCS invariance_test.cc DEPS rivet_core_pipeline rivet_sim_support Threads::Threads
  TIMEOUT 120)

# Issue 22: the head's mean moves by less than its stated U when half the head is hidden.
rivet_add_test(core_head_coverage_test SRCS head_coverage_test.cc DEPS rivet_core_pipeline rivet_sim_support
  Threads::Threads TIMEOUT 120)

# The gauge study's frames whose rim crossings the countersink ring displaced across the azimuth
# (read whole periods off and confirmed by their neighbours: false FAILs before the fix).
rivet_add_test(core_rim_crossings_test SRCS rim_crossings_test.cc
  DEPS rivet_core_pipeline rivet_sim_support rivet_sim_devices TIMEOUT 300)

# Statistics on stored records: gauge studies (type 1, type 2 crossed ANOVA) and I-MR control
# charts with the run rules, a part's statistics, and which stored results make a study's readings
# and a chart's series (computed on the measurements' summaries; storage only selects the rows).
# Pure computation; Boost.Math (header-only) for the F and t tails.
rivet_add_library(rivet_core_stats
  SRCS stats/distributions.cc stats/gauge_study_cells.cc stats/gauge_rr.cc stats/gauge_rr_intervals.cc stats/gauge_rr_range.cc stats/linearity.cc stats/type1.cc stats/control_chart.cc stats/capability.cc stats/part_statistics.cc
       stats/quality_statistics.cc
  DEPS rivet_core_conformity rivet_core_measurement rivet_core_util PRIVATE_DEPS Boost::headers)
target_link_libraries(rivet_core INTERFACE rivet_core_stats)
# The published worked examples the tests check against (tests/data/stats, sources named there).
rivet_add_test(core_stats_test
  SRCS stats/gauge_rr_test.cc stats/gauge_rr_intervals_test.cc stats/gauge_rr_range_test.cc stats/linearity_test.cc stats/type1_test.cc stats/control_chart_test.cc stats/capability_test.cc stats/part_statistics_test.cc
       stats/quality_statistics_test.cc
  DEPS rivet_core_stats
  DEFINES RIVET_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")

# Interim checks of a head on a reference artefact (ISO 10360 / ISO 14253-1 rule).
rivet_add_library(rivet_core_verify
  SRCS verify/device_check.cc
  DEPS rivet_core_measurement rivet_core_util)
target_link_libraries(rivet_core INTERFACE rivet_core_verify)
rivet_add_test(core_verify_test SRCS verify/device_check_test.cc DEPS rivet_core_verify rivet_core_pipeline rivet_sim_support
  TIMEOUT 300)
