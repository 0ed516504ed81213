# SPDX-License-Identifier: Apache-2.0
# Unit tests of the vehicle + IMU model.
add_executable(test_sim_model test_sim_model.c)
target_link_libraries(test_sim_model PRIVATE upright_hal_sim m)
add_test(NAME test_sim_model COMMAND test_sim_model)
set_tests_properties(test_sim_model PROPERTIES LABELS "unit" TIMEOUT 30)

# Closed-loop simulation tests: the real firmware step on the simulated vehicle.
add_executable(test_sim test_sim.c)
target_link_libraries(test_sim PRIVATE upright_sim m)
foreach(mode balance ratio baselines lean push nan pickup turn slope_hold slope_odometry odo_fault no_odometry pitch_error)
  add_test(NAME sim_${mode} COMMAND test_sim ${mode})
  set_tests_properties(sim_${mode} PROPERTIES LABELS "sim" TIMEOUT 60)
endforeach()

# upright-sim itself: runs every scenario and checks the targets (exit status).
add_test(NAME sim_upright_sim_targets COMMAND upright-sim)
set_tests_properties(sim_upright_sim_targets PROPERTIES LABELS "sim" TIMEOUT 60)
# ... and without wheel odometry (the speed-model path).
add_test(NAME sim_upright_sim_targets_no_odometry COMMAND upright-sim --no-odometry)
set_tests_properties(sim_upright_sim_targets_no_odometry PROPERTIES LABELS "sim" TIMEOUT 60)

# Benchmark (prints the figure): x86-64 instructions per fw_app_step under
# callgrind. Deterministic instruction count, not a timing.
find_program(VALGRIND_EXE valgrind)
if(VALGRIND_EXE)
  add_test(NAME sim_bench_step_instructions COMMAND upright-sim --bench)
  set_tests_properties(sim_bench_step_instructions PROPERTIES LABELS "bench" TIMEOUT 120)
endif()

# upright-sim's command line: numbers checked in full (exit 2).
add_test(NAME sim_cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_sim_cli.sh $<TARGET_FILE:upright-sim>)
set_tests_properties(sim_cli PROPERTIES LABELS "sim" TIMEOUT 60)
