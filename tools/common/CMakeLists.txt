# SPDX-License-Identifier: Apache-2.0
# Helpers every host tool shares: out_file.h (writing an output file without
# losing data) and num_parse.h (numbers checked in full). Library
# upright_tool_common.
add_library(upright_tool_common STATIC out_file.c num_parse.c)
target_include_directories(upright_tool_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(upright_tool_common PRIVATE upright_warnings m)
