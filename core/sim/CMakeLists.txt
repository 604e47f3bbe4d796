# The simulator of the measuring head: scenes, renderer, ground truth, presets, calibration sets.
rivet_add_library(rivet_sim
  SRCS scene.cc presets.cc artefact.cc surface.cc renderer.cc truth.cc calibration_set.cc brushing.cc
  DEPS rivet_core_util rivet_opencv nlohmann_json::nlohmann_json)

rivet_add_test(sim_test SRCS sim_test.cc DEPS rivet_sim rivet_core_image)
