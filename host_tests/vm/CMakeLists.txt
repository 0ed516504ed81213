# SPDX-License-Identifier: Apache-2.0
# host_tests/vm: real-kernel tests (ctest label vm). Each test boots the
# Debian kernel under qemu-system-x86_64 (TCG) with an initramfs holding
# statically linked test binaries (tools/vm/), runs them against real
# SocketCAN (vcan), GPIO character devices (gpio-sim) and i2c-dev (i2c-stub)
# and reports on a second serial port. Skipped (77) only without QEMU.
# Not built in sanitizer builds: the guest binaries are static.
if(CMAKE_C_FLAGS MATCHES "sanitize")
  message(STATUS "host_tests/vm: sanitizer build, vm tests not registered (static guest binaries)")
  return()
endif()

find_package(Threads REQUIRED)
set(VM_RUN ${CMAKE_CURRENT_SOURCE_DIR}/vm-run-test)
set(VM_WORK ${CMAKE_CURRENT_BINARY_DIR}/work)

# The Linux HAL backend, built here too (static) for the guest binaries.
# Without libgpiod v2 the host build still configures; the vm label fails
# with the reason instead.
find_path(VM_GPIOD_H gpiod.h)
find_library(VM_GPIOD_A NAMES libgpiod.a)
if(NOT TARGET upright_hal_linux AND (NOT VM_GPIOD_H OR NOT VM_GPIOD_A))
  message(WARNING "host_tests/vm: libgpiod-dev 2.x (static library) missing: vm tests cannot be built (run tools/setup-deps)")
  add_test(NAME vm_prerequisites COMMAND sh -c "echo 'libgpiod-dev 2.x (libgpiod.a, gpiod.h) is missing: run tools/setup-deps'; exit 1")
  set_tests_properties(vm_prerequisites PROPERTIES LABELS vm)
  return()
endif()
if(NOT TARGET upright_hal_linux)
  set(UPRIGHT_LINUX_STATIC ON)
  add_subdirectory(${PROJECT_SOURCE_DIR}/hal/linux ${CMAKE_CURRENT_BINARY_DIR}/hal_linux)
endif()
# upright-linux itself (static) when this is not the linux build.
if(NOT TARGET upright-linux AND TARGET upright_app AND TARGET upright_telemetry)
  set(UPRIGHT_LINUX_STATIC ON)
  add_subdirectory(${PROJECT_SOURCE_DIR}/firmware/linux ${CMAKE_CURRENT_BINARY_DIR}/upright_linux)
endif()

# Guest binaries: static, plain C, firmware warning flags.
add_executable(vm_selftest vm_selftest.c)
target_link_libraries(vm_selftest PRIVATE upright_warnings)
target_link_options(vm_selftest PRIVATE -static)
add_executable(test_hal_linux test_hal_linux.c)
target_link_libraries(test_hal_linux PRIVATE upright_hal_linux upright_warnings Threads::Threads)
target_link_options(test_hal_linux PRIVATE -static)

# Fixture: downloads/prepares the kernel once (cold cache: ~230 MB, ~20 s)
# so that no single test's timeout pays for it; a warm cache costs ~0 s.
add_test(NAME vm_kernel COMMAND sh -c "command -v qemu-system-x86_64 >/dev/null || { echo 'SKIP: qemu-system-x86_64 missing'; exit 77; }; exec ${PROJECT_SOURCE_DIR}/tools/vm/fetch-kernel")
set_tests_properties(vm_kernel PROPERTIES LABELS vm SKIP_RETURN_CODE 77 TIMEOUT 900
  FIXTURES_SETUP upright_vm_kernel RESOURCE_LOCK upright_vm)

function(upright_vm_test name guest)
  cmake_parse_arguments(V "" "TIMEOUT" "BINS;DATA" ${ARGN})
  if(NOT V_TIMEOUT)
    set(V_TIMEOUT 60)
  endif()
  set(cmd ${VM_RUN} --work ${VM_WORK}/${name} --guest ${CMAKE_CURRENT_SOURCE_DIR}/${guest} --timeout ${V_TIMEOUT})
  foreach(b ${V_BINS})
    list(APPEND cmd --bin ${b})
  endforeach()
  foreach(d ${V_DATA})
    list(APPEND cmd --data ${d})
  endforeach()
  add_test(NAME ${name} COMMAND ${cmd})
  # One VM at a time: the machine has 2 cores shared by everyone.
  set_tests_properties(${name} PROPERTIES LABELS vm SKIP_RETURN_CODE 77
    TIMEOUT ${V_TIMEOUT} RESOURCE_LOCK upright_vm FIXTURES_REQUIRED upright_vm_kernel)
endfunction()

add_executable(vm_drdy_drive vm_drdy_drive.c)
target_link_libraries(vm_drdy_drive PRIVATE upright_warnings)
target_link_options(vm_drdy_drive PRIVATE -static)
if(TARGET upright_telemetry)
  add_executable(vm_compare vm_compare.c)
  target_link_libraries(vm_compare PRIVATE upright_telemetry upright_warnings m)
  target_link_options(vm_compare PRIVATE -static)
endif()

upright_vm_test(vm_smoke guest-smoke.sh TIMEOUT 40 BINS $<TARGET_FILE:vm_selftest>)
upright_vm_test(vm_hal_linux guest-hal.sh TIMEOUT 60 BINS $<TARGET_FILE:test_hal_linux>)

# Hall-sensor odometry on gpio-sim lines toggled at known rates.
add_executable(test_hall_linux test_hall_linux.c)
target_link_libraries(test_hall_linux PRIVATE upright_hal_linux upright_warnings Threads::Threads m)
target_link_options(test_hall_linux PRIVATE -static)
if(TARGET upright-linux)
  upright_vm_test(vm_hall guest-hall.sh TIMEOUT 60 BINS $<TARGET_FILE:test_hall_linux> $<TARGET_FILE:upright-linux>)
else()
  upright_vm_test(vm_hall guest-hall.sh TIMEOUT 60 BINS $<TARGET_FILE:test_hall_linux>)
endif()

# The sysfs PWM backend on a folder needs no kernel: a plain unit test.
add_test(NAME hal_linux_pwm_folder COMMAND test_hal_linux pwm ${CMAKE_CURRENT_BINARY_DIR}/pwmroot)
set_tests_properties(hal_linux_pwm_folder PROPERTIES LABELS unit)
# The SocketCAN acceptance filter's table (the socket itself: vm_hal_linux).
add_test(NAME hal_linux_can_filter_table COMMAND test_hal_linux can-filter-table)
set_tests_properties(hal_linux_can_filter_table PROPERTIES LABELS unit)

# upright-linux --sim in the VM with upright-canmon, candump/cansend/cangen
# and gpio-sim (needs H3's step + simulation and H5's telemetry + monitor).
if(TARGET upright-linux AND TARGET upright-canmon AND TARGET vm_compare)
  find_program(CANDUMP candump)
  find_program(CANSEND cansend)
  find_program(CANGEN cangen)
  if(CANDUMP AND CANSEND AND CANGEN)
    upright_vm_test(vm_linux_sim guest-linux.sh TIMEOUT 60 BINS $<TARGET_FILE:upright-linux>
      $<TARGET_FILE:upright-canmon> $<TARGET_FILE:vm_compare> $<TARGET_FILE:vm_drdy_drive>
      ${CANDUMP} ${CANSEND} ${CANGEN})
    upright_vm_test(vm_lossless_60s guest-lossless.sh TIMEOUT 60 BINS $<TARGET_FILE:upright-linux>
      $<TARGET_FILE:upright-canmon> $<TARGET_FILE:vm_compare>)
    # The parameter store over SocketCAN: --store, canmon --upload, restart, corruption.
    upright_vm_test(vm_store_upload guest-store.sh TIMEOUT 90 BINS $<TARGET_FILE:upright-linux>
      $<TARGET_FILE:upright-canmon> ${CANDUMP} ${CANSEND})
  else()
    message(WARNING "host_tests/vm: can-utils (candump, cansend, cangen) missing: vm_linux_sim not registered (tools/setup-deps)")
  endif()
endif()

# upright-linux's command line (no hardware: --sim without GPIO/CAN).
if(TARGET upright-linux)
  set(_store_bin)
  if(TARGET upright-store)
    set(_store_bin $<TARGET_FILE:upright-store>)
  endif()
  add_test(NAME upright_linux_cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.sh $<TARGET_FILE:upright-linux> ${_store_bin})
  set_tests_properties(upright_linux_cli PROPERTIES LABELS unit TIMEOUT 30)
endif()
