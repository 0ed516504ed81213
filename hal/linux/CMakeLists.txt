# SPDX-License-Identifier: Apache-2.0
# hal/linux: the embedded-Linux backend (SocketCAN, libgpiod v2, i2c-dev,
# sysfs PWM, real-time loop). Library upright_hal_linux.
# UPRIGHT_LINUX_STATIC=ON links libgpiod statically (the VM tests' guest
# binaries are fully static).
option(UPRIGHT_LINUX_STATIC "Link the Linux backend's users statically" OFF)

find_path(GPIOD_INCLUDE_DIR gpiod.h)
if(UPRIGHT_LINUX_STATIC)
  find_library(GPIOD_STATIC_LIBRARY NAMES libgpiod.a)
  set(_gpiod_lib ${GPIOD_STATIC_LIBRARY})
else()
  find_library(GPIOD_LIBRARY NAMES gpiod)
  set(_gpiod_lib ${GPIOD_LIBRARY})
endif()
if(NOT GPIOD_INCLUDE_DIR OR NOT _gpiod_lib)
  message(FATAL_ERROR "libgpiod (v2 API) not found: install libgpiod-dev 2.x (tools/setup-deps; bookworm-backports on Debian 12)")
endif()
file(STRINGS ${GPIOD_INCLUDE_DIR}/gpiod.h _gpiod_v2 REGEX "gpiod_line_request_set_value")
if(NOT _gpiod_v2)
  message(FATAL_ERROR "${GPIOD_INCLUDE_DIR}/gpiod.h is the libgpiod v1 API: libgpiod-dev 2.x is needed (tools/setup-deps)")
endif()

include(${CMAKE_CURRENT_SOURCE_DIR}/can.cmake)
add_library(upright_hal_linux STATIC gpio_gpiod.c hall_gpiod.c i2c_dev.c pwm_sysfs.c rt_loop.c)
target_include_directories(upright_hal_linux PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} PRIVATE ${GPIOD_INCLUDE_DIR})
target_link_libraries(upright_hal_linux PUBLIC upright_hal upright_hal_linux_can upright_hall_speed ${_gpiod_lib}
  PRIVATE upright_warnings)
