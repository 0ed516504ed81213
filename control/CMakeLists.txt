# SPDX-License-Identifier: Apache-2.0
# control/: balance law and safety supervisor (firmware code). On the MCU it
# is built like the rest of the image (plain -Os, no per-file flags).
add_library(upright_control STATIC ctl_balance.c ctl_supervisor.c ctl_settings.c)
target_include_directories(upright_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# upright_hal: hal/hal_status.h, the error convention (nothing else of hal/).
target_link_libraries(upright_control PUBLIC upright_hal PRIVATE upright_warnings)
