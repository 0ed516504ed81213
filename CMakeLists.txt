# SPDX-License-Identifier: Apache-2.0
cmake_minimum_required(VERSION 3.20)
project(Upright VERSION 0.1.0 DESCRIPTION "Attitude fusion and balance firmware for two-wheeled self-balancing vehicles" LANGUAGES C)

# Which build this is: host (replay, simulation, tests), stm32f405 (the MCU image,
# real board or QEMU emulation) or linux (an embedded Linux board).
set(UPRIGHT_TARGET "host" CACHE STRING "Build target: host, stm32f405 or linux")
set_property(CACHE UPRIGHT_TARGET PROPERTY STRINGS host stm32f405 linux)
if(NOT UPRIGHT_TARGET MATCHES "^(host|stm32f405|linux)$")
  message(FATAL_ERROR "UPRIGHT_TARGET must be host, stm32f405 or linux, not '${UPRIGHT_TARGET}'")
endif()

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Same bits on host and MCU: no fused multiply-add contraction anywhere.
add_compile_options(-ffp-contract=off)

# Warnings for firmware code (fusion, control, hal, firmware). Tools and tests
# link against this too unless they opt out.
add_library(upright_warnings INTERFACE)
target_compile_options(upright_warnings INTERFACE
  $<$<COMPILE_LANGUAGE:C>:-Wall -Wextra -Werror -Wconversion -Wdouble-promotion -Wshadow
  -Wstrict-prototypes -Wmissing-prototypes -fno-math-errno>)

if(UPRIGHT_TARGET STREQUAL "host")
  enable_language(CXX)
  set(CMAKE_CXX_STANDARD 17)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
endif()

set(UPRIGHT_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH "Folder holding shared/broad (benchmarks only)")

add_subdirectory(fusion)
add_subdirectory(control)
add_subdirectory(hal)
add_subdirectory(firmware)
if(NOT UPRIGHT_TARGET STREQUAL "stm32f405")
  add_subdirectory(tools)
endif()
if(UPRIGHT_TARGET STREQUAL "host")
  enable_testing()
  add_subdirectory(host_tests)
endif()
