# SPDX-License-Identifier: Apache-2.0
# firmware/app: the fixed-rate step (library upright_app), used by every
# target's main, upright-sim, upright-replay and the Linux build.
add_library(upright_app STATIC fw_app.c fw_params.c fw_store.c)
target_include_directories(upright_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(upright_app PUBLIC upright_fusion upright_control upright_hal PRIVATE upright_warnings)

# The parameter file format (fw_paramfile.h): parser and writer, no heap,
# no stdio. Its own library so that host tools link only it.
add_library(upright_paramfile STATIC fw_paramfile.c)
target_include_directories(upright_paramfile PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(upright_paramfile PRIVATE upright_warnings)

# store_params.h: a parameter file bound to fw_config_t (stdio, a static
# 64 KB buffer: host and Linux only), for upright-store, upright-linux
# --params and upright-canmon --upload.
if(NOT UPRIGHT_TARGET STREQUAL "stm32f405")
  add_library(upright_store_params STATIC store_params.c)
  target_include_directories(upright_store_params PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(upright_store_params PUBLIC upright_app upright_paramfile PRIVATE upright_warnings m)
endif()
