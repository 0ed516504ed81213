# SPDX-License-Identifier: Apache-2.0
# Telemetry tests: the C table against tools/upright.dbc (canmatrix), and the
# runtime (scheduler, counters, packing, command decoding, error frames).
add_executable(tlm_dump tlm_dump.c)
target_link_libraries(tlm_dump PRIVATE upright_telemetry upright_app upright_control upright_warnings)


add_test(NAME telemetry_dbc_match
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_dbc.py $<TARGET_FILE:tlm_dump>
          ${PROJECT_SOURCE_DIR}/tools/upright.dbc --mutations)
set_tests_properties(telemetry_dbc_match PROPERTIES LABELS unit)

add_executable(test_tlm test_tlm.c)
target_link_libraries(test_tlm PRIVATE upright_telemetry upright_fusion upright_warnings m)
add_test(NAME telemetry_runtime COMMAND test_tlm)
set_tests_properties(telemetry_runtime PROPERTIES LABELS unit)

# Benchmark (prints figures; not a test): bench_tlm
add_executable(bench_tlm bench_tlm.c)
target_link_libraries(bench_tlm PRIVATE upright_telemetry upright_warnings)

# Telemetry on the real firmware step and host HAL (commands only request).
if(TARGET upright_app AND TARGET upright_hal_host)
  add_executable(test_tlm_fw test_tlm_fw.c)
  target_link_libraries(test_tlm_fw PRIVATE upright_telemetry upright_app upright_hal_host upright_warnings m)
  add_test(NAME telemetry_on_firmware COMMAND test_tlm_fw)
  set_tests_properties(telemetry_on_firmware PROPERTIES LABELS unit)
endif()
