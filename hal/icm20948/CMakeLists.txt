# SPDX-License-Identifier: Apache-2.0
# ICM-20948 (+ AK09916) IMU driver on the hal_bus_t register interface.
# Built for every target: it only needs a bus backend.
add_library(upright_icm20948 STATIC icm20948.c)
target_include_directories(upright_icm20948 PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(upright_icm20948 PUBLIC upright_hal PRIVATE upright_warnings)
