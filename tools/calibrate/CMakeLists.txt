# SPDX-License-Identifier: Apache-2.0
# tools/calibrate: upright-calibrate (drift model by Levenberg-Marquardt,
# Allan deviation, IMU calibration), upright-calsynth (synthetic traces for
# tests and the benchmark), and upright_paramload (the parameter file for
# the host tools: upright-replay, upright-sim, upright-calibrate).
# Built into ${CMAKE_BINARY_DIR}/bin.
add_library(upright_paramload STATIC paramload.c)
target_include_directories(upright_paramload PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(upright_paramload PUBLIC upright_paramfile upright_replay_config upright_fusion upright_app
  PRIVATE upright_warnings)

add_library(upright_calib STATIC calib_lm.c calib_drift.c calib_allan.c calib_imu.c calib_mat3.c calib_trace.c)
target_include_directories(upright_calib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(upright_calib PUBLIC upright_fusion upright_hal_host m PRIVATE upright_warnings)

add_executable(upright-calibrate upright_calibrate.c)
target_compile_definitions(upright-calibrate PRIVATE UPRIGHT_CALIBRATE_SRC_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(upright-calibrate PRIVATE upright_calib upright_paramload upright_warnings)

add_executable(upright-calsynth upright_calsynth.c)
target_link_libraries(upright-calsynth PRIVATE upright_calib upright_paramfile upright_hal_host upright_tool_common
  upright_warnings)

set_target_properties(upright-calibrate upright-calsynth PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
