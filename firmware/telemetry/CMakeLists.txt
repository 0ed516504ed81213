# upright_telemetry: CAN telemetry + commands (tlm.h), protocol in tools/upright.dbc.
# Firmware code: upright_warnings, no heap, single precision.
add_library(upright_telemetry STATIC tlm.c)
target_include_directories(upright_telemetry PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}
  ${PROJECT_SOURCE_DIR}/firmware/app
  ${PROJECT_SOURCE_DIR}/fusion
  ${PROJECT_SOURCE_DIR}/control)
target_link_libraries(upright_telemetry PUBLIC upright_hal PRIVATE upright_warnings)
