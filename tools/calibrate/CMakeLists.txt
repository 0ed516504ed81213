# tools/calibrate: upright-calibrate (drift model by Levenberg-Marquardt,
# Allan deviation, IMU calibration), upright-calsynth (synthetic traces for
# tests and the benchmark), and upright_paramload (the parameter file for
# the host tools: upright-replay, upright-sim, upright-calibrate).
add_library(upright_paramload STATIC paramload.c)
target_include_directories(upright_paramload PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(upright_paramload PUBLIC upright_paramfile upright_replay_config upright_fusion upright_app
  PRIVATE upright_warnings)

add_library(upright_calib STATIC calib_lm.c)
target_include_directories(upright_calib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(upright_calib PUBLIC m PRIVATE upright_warnings)
