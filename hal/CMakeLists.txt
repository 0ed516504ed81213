# SPDX-License-Identifier: Apache-2.0
# hal/: one header per interface (this folder), a folder per backend, and
# device drivers written against the interfaces.
add_library(upright_hal INTERFACE)
target_include_directories(upright_hal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})

foreach(d icm20948 hall ${UPRIGHT_TARGET})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${d}/CMakeLists.txt)
    add_subdirectory(${d})
  endif()
endforeach()
# The host backend is also used by the Linux build's simulation/tests.
if(UPRIGHT_TARGET STREQUAL "linux" AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/host/CMakeLists.txt)
  add_subdirectory(host)
endif()
# The simulated board (vehicle, IMU, hall sensors): host and Linux builds.
if(NOT UPRIGHT_TARGET STREQUAL "stm32f405")
  add_subdirectory(sim)
endif()
