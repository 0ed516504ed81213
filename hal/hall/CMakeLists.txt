# SPDX-License-Identifier: Apache-2.0
# Wheel speed and ticks from hall / A-B encoder edges (hall_speed.h): the
# target-independent part of the odometry drivers of hal/stm32f405 and
# hal/linux. Built for every target.
add_library(upright_hall_speed STATIC hall_speed.c)
target_include_directories(upright_hall_speed PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(upright_hall_speed PUBLIC upright_hal PRIVATE upright_warnings)
