# SPDX-License-Identifier: Apache-2.0
# Calibration tests: the parameter file (format, exact number conversion,
# every error, the consumers' binding), the Levenberg-Marquardt solver on
# known problems (label unit); upright-calibrate on synthetic and real data
# (label replay).
set(_tmp ${CMAKE_CURRENT_BINARY_DIR}/tmp)
file(MAKE_DIRECTORY ${_tmp})

add_executable(test_paramfile test_paramfile.c)
target_link_libraries(test_paramfile PRIVATE upright_paramload upright_warnings)
foreach(c values roundtrip file errors units paramload)
  add_test(NAME paramfile.${c} COMMAND test_paramfile ${c} ${_tmp})
  set_tests_properties(paramfile.${c} PROPERTIES LABELS unit TIMEOUT 120)
endforeach()

add_executable(test_lm test_lm.c)
target_link_libraries(test_lm PRIVATE upright_calib upright_warnings)
foreach(c boxbod mgh10 scaled linear rosenbrock bounds nan)
  add_test(NAME calib_lm.${c} COMMAND test_lm ${c})
  set_tests_properties(calib_lm.${c} PROPERTIES LABELS unit TIMEOUT 60)
endforeach()

add_executable(test_calib test_calib.c)
target_link_libraries(test_calib PRIVATE upright_calib upright_warnings)
foreach(c drift_exact drift_noise drift_scaled drift_constant drift_nan allan_white allan_rrw mat3)
  add_test(NAME calib.${c} COMMAND test_calib ${c})
  set_tests_properties(calib.${c} PROPERTIES LABELS unit TIMEOUT 60)
endforeach()

# upright-calibrate / upright-calsynth / upright-replay --params from the command line (label replay).
set(_bin ${CMAKE_BINARY_DIR}/bin)
set(_data ${CMAKE_CURRENT_SOURCE_DIR}/../data)
foreach(c drift_synth static_attitude drift_nan drift_refuse cli imu_synth imu_six imu_refuse broad_excerpt
          replay_params)
  add_test(NAME calibrate_cli.${c}
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_calibrate_cli.py ${_bin} ${_data} ${_tmp}/cli_${c} ${c})
  set_tests_properties(calibrate_cli.${c} PROPERTIES LABELS replay TIMEOUT 240)
endforeach()
add_test(NAME calibrate_cli.sim_params
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_calibrate_cli.py ${_bin} ${_data} ${_tmp}/cli_sim_params sim_params)
set_tests_properties(calibrate_cli.sim_params PROPERTIES LABELS sim TIMEOUT 240)
