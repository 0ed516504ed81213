# SPDX-License-Identifier: Apache-2.0
# Unit tests of the firmware step on the in-memory board (hal/sim).
add_executable(test_fw_app test_fw_app.c)
target_link_libraries(test_fw_app PRIVATE upright_hal_sim upright_app m)
add_test(NAME test_fw_app COMMAND test_fw_app)
set_tests_properties(test_fw_app PROPERTIES LABELS "unit" TIMEOUT 60)

# The one error convention (hal_status.h) across the inits of the firmware paths.
add_executable(test_status test_status.c)
target_link_libraries(test_status PRIVATE upright_hal_sim upright_app upright_telemetry m)
add_test(NAME test_status COMMAND test_status)
set_tests_properties(test_status PROPERTIES LABELS "unit" TIMEOUT 30)
