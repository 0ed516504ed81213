# SPDX-License-Identifier: Apache-2.0
# Host HAL backend: clock, watchdog, CAN, motor, GPIO, power.
add_executable(test_hal_host test_hal_host.c)
target_link_libraries(test_hal_host PRIVATE upright_hal_host upright_warnings)
target_include_directories(test_hal_host PRIVATE ${PROJECT_SOURCE_DIR}/host_tests/common)
foreach(c clock_ticks clock_wrap watchdog watchdog_wrap can_overflow can_params motor gpio power board imu_push)
  add_test(NAME hal_host.${c} COMMAND test_hal_host ${c})
  set_tests_properties(hal_host.${c} PROPERTIES LABELS unit TIMEOUT 30)
endforeach()
