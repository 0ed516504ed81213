# SPDX-License-Identifier: Apache-2.0
# Register-level host test of the STM32F405 HAL backend (label unit): the
# drivers QEMU does not model, built with their register blocks in RAM.
set(_st ${PROJECT_SOURCE_DIR}/hal/stm32f405)
add_executable(stm32_regs_test stm32_regs_test.c stm32_test_blocks.c ${_st}/motor.c ${_st}/can.c ${_st}/iwdg.c ${_st}/i2c.c
               ${_st}/gpio.c ${_st}/power.c)
target_include_directories(stm32_regs_test PRIVATE ${_st})
target_compile_definitions(stm32_regs_test PRIVATE STM32_REGS_HOST_TEST UPRIGHT_EMU=0)
target_link_libraries(stm32_regs_test PRIVATE upright_icm20948 upright_hal_host upright_hal upright_warnings m)
add_test(NAME stm32_hal_registers COMMAND stm32_regs_test)
set_tests_properties(stm32_hal_registers PROPERTIES LABELS "unit;stm32" TIMEOUT 30)
add_executable(stm32_hall_test stm32_hall_test.c stm32_test_blocks.c ${_st}/hall.c ${_st}/gpio.c)
target_include_directories(stm32_hall_test PRIVATE ${_st})
target_compile_definitions(stm32_hall_test PRIVATE STM32_REGS_HOST_TEST UPRIGHT_EMU=0)
target_link_libraries(stm32_hall_test PRIVATE upright_hall_speed upright_hal upright_warnings m)
add_test(NAME stm32_hal_hall COMMAND stm32_hall_test)
set_tests_properties(stm32_hal_hall PROPERTIES LABELS "unit;stm32" TIMEOUT 30)
add_executable(stm32_clock_test stm32_clock_test.c stm32_test_blocks.c ${_st}/clock.c)
target_include_directories(stm32_clock_test PRIVATE ${_st})
target_compile_definitions(stm32_clock_test PRIVATE STM32_REGS_HOST_TEST UPRIGHT_EMU=0)
target_link_libraries(stm32_clock_test PRIVATE upright_hal upright_warnings)
add_test(NAME stm32_hal_clock COMMAND stm32_clock_test)
set_tests_properties(stm32_hal_clock PROPERTIES LABELS "unit;stm32" TIMEOUT 30)
# The flash interface (parameter store sectors) against its register model,
# with the parameter store written and read back through it.
add_executable(stm32_flash_test stm32_flash_test.c stm32_test_blocks.c ${_st}/flash.c)
target_include_directories(stm32_flash_test PRIVATE ${_st})
target_compile_definitions(stm32_flash_test PRIVATE STM32_REGS_HOST_TEST UPRIGHT_EMU=0)
target_link_libraries(stm32_flash_test PRIVATE upright_app upright_hal upright_warnings)
add_test(NAME stm32_hal_flash COMMAND stm32_flash_test)
set_tests_properties(stm32_hal_flash PROPERTIES LABELS "unit;stm32" TIMEOUT 30)

# Label qemu: the STM32F405 image on QEMU netduinoplus2 against the host.
# The images are built in build/stm32f405-qemu and build/stm32f405 (the
# fixture qemu_build_images); each replay then takes well under 5 s.
find_program(UPRIGHT_QEMU_ARM qemu-system-arm)
find_program(UPRIGHT_ARM_GCC arm-none-eabi-gcc)
if(NOT UPRIGHT_QEMU_ARM OR NOT UPRIGHT_ARM_GCC)
  message(WARNING "qemu tests not registered: need qemu-system-arm and gcc-arm-none-eabi (tools/setup-deps)")
  return()
endif()
if(NOT TARGET upright-replay OR NOT TARGET upright-trace2bin OR NOT TARGET upright-bin2csv)
  message(WARNING "qemu tests not registered: upright-replay / upright-trace2bin / upright-bin2csv missing")
  return()
endif()

# closed-loop simulated ride (the hal/sim vehicle + IMU model driving fw_app_step)
add_executable(upright-qemu-simtrace qemu_simtrace.c)
target_link_libraries(upright-qemu-simtrace PRIVATE upright_hal_sim upright_app upright_warnings)

set(_py /usr/bin/python3)
set(_t ${CMAKE_CURRENT_SOURCE_DIR}/qemu_test.py)
set(_emu ${PROJECT_SOURCE_DIR}/build/stm32f405-qemu)
set(_board ${PROJECT_SOURCE_DIR}/build/stm32f405)
set(_common --root ${PROJECT_SOURCE_DIR} --host-bin $<TARGET_FILE_DIR:upright-replay>
            --emu-build ${_emu} --board-build ${_board})
set(_data ${PROJECT_SOURCE_DIR}/host_tests/data)

set(_simflag)
if(TARGET upright-qemu-simtrace)
  set(_simflag --simtrace)
endif()
add_test(NAME qemu_build_images COMMAND ${_py} ${_t} build ${_common} --host-build ${CMAKE_BINARY_DIR} ${_simflag})
set_tests_properties(qemu_build_images PROPERTIES LABELS qemu FIXTURES_SETUP qemu_images TIMEOUT 900
                     RESOURCE_LOCK stm32_build_dirs)

set(_rate 285.714286)
add_test(NAME qemu_broad02_9d_bitexact COMMAND ${_py} ${_t} replay ${_common}
         ${_data}/broad_02_slow_rotation_excerpt.csv.gz ${_rate})
add_test(NAME qemu_broad21_9d_bitexact COMMAND ${_py} ${_t} replay ${_common}
         ${_data}/broad_21_fast_combined_excerpt.csv.gz ${_rate})
add_test(NAME qemu_broad21_6d_bitexact COMMAND ${_py} ${_t} replay ${_common} --6d
         ${_data}/broad_21_fast_combined_excerpt.csv.gz ${_rate})
add_test(NAME qemu_vehicle_sim_bitexact COMMAND ${_py} ${_t} vehicle ${_common})
add_test(NAME qemu_corrupt_input_rejected COMMAND ${_py} ${_t} corrupt ${_common}
         ${_data}/broad_02_slow_rotation_excerpt.csv.gz)
if(TARGET upright-qemu-simtrace)
  add_test(NAME qemu_sim_closed_loop_bitexact COMMAND ${_py} ${_t} simloop ${_common}
           $<TARGET_FILE:upright-qemu-simtrace>)
  set_tests_properties(qemu_sim_closed_loop_bitexact PROPERTIES LABELS qemu FIXTURES_REQUIRED qemu_images
                       TIMEOUT 60)
endif()
add_test(NAME qemu_hardfault_motors_off COMMAND ${_py} ${_t} fault ${_common})
# The parameter store in flash sectors 10/11 (QEMU -device loader): fallbacks
# and "never arms on parameters that failed validation" on the emulated MCU.
if(TARGET upright-store)
  add_test(NAME qemu_store_fallback COMMAND ${_py} ${CMAKE_CURRENT_SOURCE_DIR}/qemu_store_test.py
           --root ${PROJECT_SOURCE_DIR} --host-bin $<TARGET_FILE_DIR:upright-store> --emu-build ${_emu})
  set_tests_properties(qemu_store_fallback PROPERTIES LABELS qemu FIXTURES_REQUIRED qemu_images TIMEOUT 120)
endif()
# the fusion with odometry on (tools/bench/m4_fusion_bench.c), MCU against host
add_test(NAME qemu_fusion_odometry_bitexact COMMAND ${_py} ${_t} m4fusion ${_common})
add_test(NAME qemu_budget_image COMMAND ${_py} ${_t} budget ${_common} image)
# fusion and control flash of the real-board image at plain -Os within budget.py's guards (issue 10).
add_test(NAME qemu_budget_fusion_control COMMAND ${_py} ${_t} budget ${_common} core)
set_tests_properties(qemu_broad02_9d_bitexact qemu_broad21_9d_bitexact qemu_broad21_6d_bitexact
                     qemu_vehicle_sim_bitexact qemu_corrupt_input_rejected qemu_hardfault_motors_off
                     qemu_budget_image qemu_budget_fusion_control qemu_fusion_odometry_bitexact
                     PROPERTIES LABELS qemu FIXTURES_REQUIRED qemu_images TIMEOUT 60)
