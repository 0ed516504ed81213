# SPDX-License-Identifier: Apache-2.0
# STM32F405 image: upright-stm32f405.elf (+ .bin .hex .map), the size print,
# budget check, and the flash / debug targets (OpenOCD + ST-Link).
# UPRIGHT_EMU=ON (preset stm32f405-qemu): same image for QEMU netduinoplus2.
if(NOT CMAKE_CROSSCOMPILING)
  message(FATAL_ERROR "UPRIGHT_TARGET=stm32f405 needs the toolchain file firmware/stm32f405/toolchain.cmake (use the preset)")
endif()

set(_img upright-stm32f405)
# main.c: the real board's main; emu_main.c: the QEMU harness (UPRIGHT_EMU).
if(UPRIGHT_EMU)
  add_executable(upright_fw emu_main.c startup.c)
else()
  add_executable(upright_fw main.c startup.c)
endif()
set_target_properties(upright_fw PROPERTIES OUTPUT_NAME ${_img} SUFFIX .elf)
set(_libs upright_app upright_fusion upright_control upright_hal_stm32f405)
if(NOT UPRIGHT_EMU)
  list(APPEND _libs upright_icm20948 upright_telemetry)
endif()
target_link_libraries(upright_fw PRIVATE ${_libs} upright_warnings)
target_link_options(upright_fw PRIVATE
  -T${CMAKE_CURRENT_SOURCE_DIR}/stm32f405.ld
  -Wl,-Map=${CMAKE_CURRENT_BINARY_DIR}/${_img}.map
  -Wl,--print-memory-usage)
set_target_properties(upright_fw PROPERTIES LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/stm32f405.ld)

find_program(UPRIGHT_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
add_custom_command(TARGET upright_fw POST_BUILD
  COMMAND ${CMAKE_OBJCOPY} -O binary $<TARGET_FILE:upright_fw> ${CMAKE_CURRENT_BINARY_DIR}/${_img}.bin
  COMMAND ${CMAKE_OBJCOPY} -O ihex $<TARGET_FILE:upright_fw> ${CMAKE_CURRENT_BINARY_DIR}/${_img}.hex
  COMMAND ${CMAKE_SIZE} $<TARGET_FILE:upright_fw>
  COMMAND ${UPRIGHT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/budget.py
          --map ${CMAKE_CURRENT_BINARY_DIR}/${_img}.map --elf $<TARGET_FILE:upright_fw>
          --build ${CMAKE_BINARY_DIR} --size ${CMAKE_SIZE} --report-only
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/${_img}.bin ${CMAKE_CURRENT_BINARY_DIR}/${_img}.hex
  VERBATIM)

# flash / debug: OpenOCD with an ST-Link; without OpenOCD, flash uses
# st-flash (stlink-tools, what tools/setup-deps installs: Debian 12's openocd
# cannot be installed next to libgpiod-dev 2.x). board.md lists dfu-util too.
find_program(UPRIGHT_OPENOCD openocd)
find_program(UPRIGHT_STFLASH st-flash)
find_program(UPRIGHT_GDB NAMES gdb-multiarch arm-none-eabi-gdb)
set(_ocd_cfg ${CMAKE_CURRENT_SOURCE_DIR}/openocd.cfg)
set(_bin ${CMAKE_CURRENT_BINARY_DIR}/${_img}.bin)
if(UPRIGHT_OPENOCD)
  add_custom_target(flash
    COMMAND ${UPRIGHT_OPENOCD} -f ${_ocd_cfg} -c "program $<TARGET_FILE:upright_fw> verify reset exit"
    DEPENDS upright_fw USES_TERMINAL VERBATIM
    COMMENT "Flashing ${_img}.elf through OpenOCD / ST-Link")
elseif(UPRIGHT_STFLASH)
  add_custom_target(flash
    COMMAND ${UPRIGHT_STFLASH} --reset write ${_bin} 0x08000000
    DEPENDS upright_fw USES_TERMINAL VERBATIM
    COMMENT "Flashing ${_img}.bin through st-flash / ST-Link (openocd not found)")
else()
  add_custom_target(flash
    COMMAND ${CMAKE_COMMAND} -E echo "flash: neither openocd nor st-flash found (apt-get install stlink-tools), see firmware/stm32f405/board.md"
    COMMAND ${CMAKE_COMMAND} -E false
    DEPENDS upright_fw VERBATIM)
endif()
if(UPRIGHT_OPENOCD AND UPRIGHT_GDB)
  add_custom_target(debug
    COMMAND ${UPRIGHT_GDB} $<TARGET_FILE:upright_fw>
            -ex "target extended-remote | ${UPRIGHT_OPENOCD} -f ${_ocd_cfg} -c \"gdb_port pipe\""
            -ex "monitor reset halt" -ex "load" -ex "break main"
    DEPENDS upright_fw USES_TERMINAL VERBATIM
    COMMENT "Debugging ${_img}.elf: gdb over an OpenOCD pipe")
else()
  add_custom_target(debug
    COMMAND ${CMAKE_COMMAND} -E echo "debug: needs openocd and gdb-multiarch (board.md: st-util from stlink-tools is the gdb server alternative)"
    COMMAND ${CMAKE_COMMAND} -E false
    DEPENDS upright_fw VERBATIM)
endif()
