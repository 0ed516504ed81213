# SPDX-License-Identifier: Apache-2.0
# Host replay tools: upright-replay (CSV trace -> fusion results CSV),
# upright-trace2bin / upright-bin2csv (hal_trace.h binary files <-> CSV).
# Built into ${CMAKE_BINARY_DIR}/bin.
add_library(upright_replay_config STATIC replay_config.c)
target_include_directories(upright_replay_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(upright_replay_config PUBLIC upright_fusion PRIVATE upright_warnings)

add_executable(upright-replay upright_replay.c)
target_link_libraries(upright-replay PRIVATE upright_replay_config upright_paramload upright_fusion upright_hal_host
  upright_tool_common upright_warnings)

add_executable(upright-trace2bin upright_trace2bin.c)
target_link_libraries(upright-trace2bin PRIVATE upright_hal_host upright_tool_common upright_warnings)

add_executable(upright-bin2csv upright_bin2csv.c)
target_link_libraries(upright-bin2csv PRIVATE upright_hal_host upright_tool_common upright_warnings)

set_target_properties(upright-replay upright-trace2bin upright-bin2csv PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
