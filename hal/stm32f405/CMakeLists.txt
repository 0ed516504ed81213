# SPDX-License-Identifier: Apache-2.0
# STM32F405 HAL backend (hal_stm32f405.h). UPRIGHT_EMU=ON builds the QEMU
# netduinoplus2 variant: semihosting IMU source / motor sink / result sink.
option(UPRIGHT_EMU "STM32F405 image for QEMU netduinoplus2 (semihosting I/O)" OFF)
set(_src clock.c gpio.c motor.c i2c.c can.c iwdg.c power.c hall.c board.c flash.c)
if(UPRIGHT_EMU)
  list(APPEND _src semihost.c)
endif()
add_library(upright_hal_stm32f405 STATIC ${_src})
target_include_directories(upright_hal_stm32f405 PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(upright_hal_stm32f405 PUBLIC UPRIGHT_EMU=$<BOOL:${UPRIGHT_EMU}>)
target_link_libraries(upright_hal_stm32f405 PUBLIC upright_hal upright_hall_speed PRIVATE upright_warnings)
