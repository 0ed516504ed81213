# SPDX-License-Identifier: Apache-2.0
# Benchmark (not a test): upright-bench-step (C, ns per fusion_step) and the
# upright-bench driver script (BROAD RMSE over ../shared/broad, ns and
# callgrind instructions per step, PASS/FAIL against the issue's targets).
add_executable(upright-bench-step upright_bench_step.c)
# The host build of the M4 benchmark program: the CRC the emulated MCU must match.
add_executable(upright-m4-fusion-bench m4_fusion_bench.c)
target_link_libraries(upright-m4-fusion-bench PRIVATE upright_fusion upright_warnings)
set_target_properties(upright-m4-fusion-bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
target_link_libraries(upright-bench-step PRIVATE upright_fusion upright_hal_host upright_warnings)
set_target_properties(upright-bench-step PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/bin/upright-bench
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/bin
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/upright-bench ${CMAKE_BINARY_DIR}/bin/upright-bench
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/upright-bench VERBATIM)
add_custom_target(upright-bench-script ALL DEPENDS ${CMAKE_BINARY_DIR}/bin/upright-bench)
