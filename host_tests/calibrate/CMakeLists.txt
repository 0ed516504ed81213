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
