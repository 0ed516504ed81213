# Unit tests of the firmware step on the in-memory board (hal/sim).
add_executable(test_fw_app test_fw_app.c)
target_link_libraries(test_fw_app PRIVATE upright_hal_sim upright_app m)
add_test(NAME test_fw_app COMMAND test_fw_app)
set_tests_properties(test_fw_app PROPERTIES LABELS "unit" TIMEOUT 60)
