# upright-canmon: SocketCAN monitor / candump-log replay / CSV -> trace / frame encoder
# for the telemetry in tools/upright.dbc. upright-busload and upright-dbc-shift are
# Python scripts next to it (run from the source tree).
add_executable(upright-canmon canmon.c)
target_link_libraries(upright-canmon PRIVATE upright_telemetry upright_warnings m)
