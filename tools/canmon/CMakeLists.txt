# upright-canmon: SocketCAN monitor / candump-log replay / CSV -> trace / frame encoder
# for the telemetry in tools/upright.dbc. upright-busload and upright-dbc-shift are
# Python scripts next to it (run from the source tree).
add_executable(upright-canmon canmon.c upload.c)
target_link_libraries(upright-canmon PRIVATE upright_telemetry upright_store_params upright_app upright_control upright_warnings m)
# Statically linked copy for the real-kernel (VM) tests' initramfs.
if(NOT CMAKE_C_FLAGS MATCHES "sanitize")
  add_executable(upright-canmon-static canmon.c upload.c)
  target_link_libraries(upright-canmon-static PRIVATE upright_telemetry upright_store_params upright_app upright_control upright_warnings m)
  target_link_options(upright-canmon-static PRIVATE -static)
endif()
