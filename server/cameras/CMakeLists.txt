# Capture's cameras (camera.h): the simulated head, a spool folder of raw frames, and a GenICam
# camera over GigE Vision (genicam_camera.h, on Aravis). Only this library links Aravis; the
# service sees the Camera interface.
rivet_add_library(rivet_server_cameras
  SRCS camera.cc genicam_camera.cc
  DEPS rivet_core_image rivet_sim rivet_core_util spdlog::spdlog
  PRIVATE_DEPS PkgConfig::ARAVIS)

# GenICam capture on Aravis's in-process fake camera (no hardware, nothing broadcast).
rivet_add_test(server_genicam_test SRCS genicam_camera_test.cc
  DEPS rivet_server rivet_sim_support rivet_service_support rivet_fake_camera_support PkgConfig::ARAVIS
  TIMEOUT 300)
