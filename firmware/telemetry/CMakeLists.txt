# SPDX-License-Identifier: Apache-2.0
# upright_telemetry: CAN telemetry + commands (tlm.h), protocol in tools/upright.dbc.
# Firmware code: upright_warnings, no heap, single precision.
add_library(upright_telemetry STATIC tlm.c)
# tlm.h needs firmware/app/fw_snapshot.h only; tlm_fw_app.h (the binding to
# the step) is for mains that link upright_app too.
target_include_directories(upright_telemetry PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}
  ${PROJECT_SOURCE_DIR}/firmware/app)
# tlm.c checks its ParamStatus codes against fw_params.h (which includes
# fw_app.h): the fusion and control headers, privately.
target_link_libraries(upright_telemetry PUBLIC upright_hal PRIVATE upright_fusion upright_control upright_warnings)
