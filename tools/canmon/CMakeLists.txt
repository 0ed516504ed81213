# SPDX-License-Identifier: Apache-2.0
# upright-canmon: SocketCAN monitor / candump-log replay / CSV -> trace / frame encoder
# for the telemetry in tools/upright.dbc. upright-busload and upright-dbc-shift are
# Python scripts next to it (run from the source tree).
# Live mode receives through the Linux HAL's SocketCAN code (hal/linux/can_socket.c).
include(${PROJECT_SOURCE_DIR}/hal/linux/can.cmake)
add_executable(upright-canmon canmon.c candump.c upload.c)
target_link_libraries(upright-canmon PRIVATE upright_telemetry upright_store_params upright_app upright_control
  upright_hal_linux_can upright_tool_common upright_warnings m)
# Statically linked copy for the real-kernel (VM) tests' initramfs.
if(NOT CMAKE_C_FLAGS MATCHES "sanitize")
  add_executable(upright-canmon-static canmon.c candump.c upload.c)
  target_link_libraries(upright-canmon-static PRIVATE upright_telemetry upright_store_params upright_app upright_control
    upright_hal_linux_can upright_tool_common upright_warnings m)
  target_link_options(upright-canmon-static PRIVATE -static)
endif()
