# Fusion core tests: math against Eigen / double libm, RK4 order, the Kalman
# filter's matrix steps against a plain Eigen filter, the paper's static
# claims, robustness to bad input, and the settings' defaults and ranges.
foreach(t test_math test_quat test_rk4 test_kf test_static test_robust test_settings)
  add_executable(fusion_${t} ${t}.cpp)
  target_link_libraries(fusion_${t} PRIVATE upright_fusion Eigen3::Eigen)
  add_test(NAME fusion.${t} COMMAND fusion_${t})
  set_tests_properties(fusion.${t} PROPERTIES LABELS unit)
endforeach()
