# SPDX-License-Identifier: Apache-2.0
# upright-canmon tests (label unit): replay path on generated candump logs,
# CSV -> trace through upright-replay's reader, base id, robustness, encoder;
# busload and DBC shift scripts.
add_executable(canmon_gen_log gen_log.c)
target_link_libraries(canmon_gen_log PRIVATE upright_telemetry upright_fusion upright_warnings m)
add_executable(canmon_trace_read trace_read.c)
target_link_libraries(canmon_trace_read PRIVATE upright_hal_host upright_warnings)

foreach(c decode trace baseid robust encode outputs nul relog numbers clock wheel)
  add_test(NAME canmon_replay_${c}
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_replay.py $<TARGET_FILE:upright-canmon>
            $<TARGET_FILE:canmon_gen_log> $<TARGET_FILE:canmon_trace_read> ${CMAKE_CURRENT_BINARY_DIR}/work_${c} ${c})
  set_tests_properties(canmon_replay_${c} PROPERTIES LABELS unit)
endforeach()
add_test(NAME canmon_busload
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_dbc_tools.py ${PROJECT_SOURCE_DIR}/tools busload)
add_test(NAME canmon_dbc_shift
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_dbc_tools.py ${PROJECT_SOURCE_DIR}/tools shift)
set_tests_properties(canmon_busload canmon_dbc_shift PROPERTIES LABELS unit)

# A ride recorded over CAN (raw-IMU frames) replays through the core.
if(TARGET upright-replay)
  add_executable(canmon_ride_to_can ride_to_can.c)
  target_link_libraries(canmon_ride_to_can PRIVATE upright_telemetry upright_hal_host upright_warnings)
  add_test(NAME canmon_ride_replays_through_core
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_ride.py $<TARGET_FILE:upright-canmon>
            $<TARGET_FILE:canmon_ride_to_can> $<TARGET_FILE:upright-replay> ${CMAKE_CURRENT_BINARY_DIR}/work_ride)
  set_tests_properties(canmon_ride_replays_through_core PROPERTIES LABELS "unit;replay")
endif()

# Real kernel (label vm): the live SocketCAN path under a 6300-frame burst.
if(TARGET upright-canmon-static AND EXISTS ${PROJECT_SOURCE_DIR}/host_tests/vm/vm-run-test)
  add_test(NAME canmon_vm_burst
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/vm-canmon-burst $<TARGET_FILE:canmon_gen_log> $<TARGET_FILE:upright-canmon>
            $<TARGET_FILE:upright-canmon-static> ${CMAKE_CURRENT_BINARY_DIR}/work_vm_burst)
  set_tests_properties(canmon_vm_burst PROPERTIES LABELS vm SKIP_RETURN_CODE 77 TIMEOUT 60 RESOURCE_LOCK upright_vm
    FIXTURES_REQUIRED upright_vm_kernel)
endif()
