# SPDX-License-Identifier: Apache-2.0
# toolchain.cmake — cross toolchain for the STM32F405 image (Cortex-M4F,
# single-precision FPU, hard-float ABI), Debian's gcc-arm-none-eabi + newlib.
# Used by the presets stm32f405 (real board) and stm32f405-qemu (emulation).
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)
set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
set(CMAKE_OBJCOPY arm-none-eabi-objcopy CACHE FILEPATH "objcopy")
set(CMAKE_SIZE arm-none-eabi-size CACHE FILEPATH "size")
# No host executables can be run: test compiles build a static library.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

set(UPRIGHT_MCU_FLAGS "-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard")
set(CMAKE_C_FLAGS_INIT "${UPRIGHT_MCU_FLAGS} -ffp-contract=off -ffunction-sections -fdata-sections -fno-common -Werror -fstack-usage -fcallgraph-info=su")
set(CMAKE_ASM_FLAGS_INIT "${UPRIGHT_MCU_FLAGS}")
# nano newlib, no syscalls (nosys: the image makes no newlib I/O calls; the
# emulation build talks to QEMU through raw semihosting instructions).
set(CMAKE_EXE_LINKER_FLAGS_INIT "${UPRIGHT_MCU_FLAGS} -Wl,--gc-sections -specs=nano.specs -specs=nosys.specs -nostartfiles")

set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
