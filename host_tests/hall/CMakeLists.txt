# SPDX-License-Identifier: Apache-2.0
# The shared hall / encoder speed estimator (hal/hall/hall_speed.h).
add_executable(test_hall_speed test_hall_speed.c)
target_link_libraries(test_hall_speed PRIVATE upright_hall_speed upright_warnings m)
add_test(NAME hall_speed COMMAND test_hall_speed)
set_tests_properties(hall_speed PROPERTIES LABELS unit TIMEOUT 30)
