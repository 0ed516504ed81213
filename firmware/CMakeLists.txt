# SPDX-License-Identifier: Apache-2.0
# firmware/: the fixed-rate application step (app/), telemetry (telemetry/)
# and a thin main per target (stm32f405/, linux/). Host "mains" are the
# tools upright-replay and upright-sim.
foreach(d app telemetry ${UPRIGHT_TARGET})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${d}/CMakeLists.txt)
    add_subdirectory(${d})
  endif()
endforeach()
