# SPDX-License-Identifier: Apache-2.0
# ICM-20948 driver against the register-level model (hal/host/icm20948_model).
add_executable(test_icm20948 test_icm20948.c)
target_link_libraries(test_icm20948 PRIVATE upright_icm20948 upright_hal_host upright_warnings m)
target_include_directories(test_icm20948 PRIVATE ${PROJECT_SOURCE_DIR}/host_tests/common)
foreach(c probe_config config_matrix bad_config scaling mag_axes convert_raw wrong_whoami
          bus_fail_every_step reset_timeout reset_slow aux_hang init_worst_case read_errors stuck saturation mag_overflow
          mag_missing mag_lost_running mag_constant_field mag_drdy data_ready hal_imu one_burst free_run)
  add_test(NAME icm20948.${c} COMMAND test_icm20948 ${c})
  set_tests_properties(icm20948.${c} PROPERTIES LABELS unit TIMEOUT 30)
endforeach()

# Figures (not a test): init transfers/delays, bytes per sample, host ns per read, RAM.
add_executable(bench_icm20948 bench_icm20948.c)
target_link_libraries(bench_icm20948 PRIVATE upright_icm20948 upright_hal_host upright_warnings)
