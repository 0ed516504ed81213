# SPDX-License-Identifier: Apache-2.0
# tools/sim: upright-sim, the closed-loop simulation: the scenarios, the
# runner and metrics (upright_sim) and the CLI. The vehicle, IMU and hall
# model and the simulated board are the HAL backend hal/sim (upright_hal_sim).
add_library(upright_sim STATIC sim_run.c)
target_include_directories(upright_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(upright_sim PUBLIC upright_hal_sim upright_app upright_hal upright_calib m PRIVATE upright_warnings)

add_executable(upright-sim sim_main.c)
target_compile_definitions(upright-sim PRIVATE UPRIGHT_SIM_SRC_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(upright-sim PRIVATE upright_sim upright_paramload upright_tool_common upright_warnings)

# upright-faults: the fault campaign (sim_faults.h), one ctest per scenario
# (label faults, host_tests/faults).
add_library(upright_faults STATIC sim_faults.c)
target_include_directories(upright_faults PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(upright_faults PUBLIC upright_sim upright_telemetry upright_hal_host m PRIVATE upright_warnings)
add_executable(upright-faults faults_main.c)
target_link_libraries(upright-faults PRIVATE upright_faults upright_tool_common upright_warnings)

# upright-soak: the soak benchmark (24 simulated hours by default).
add_executable(upright-soak soak_main.c)
target_link_libraries(upright-soak PRIVATE upright_sim upright_warnings m)
