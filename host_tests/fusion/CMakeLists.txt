# SPDX-License-Identifier: Apache-2.0
# Fusion core tests: math against Eigen / double libm, RK4 order, the Kalman
# filter's matrix steps against a plain Eigen filter, the paper's static
# claims, robustness to bad input, and the settings' defaults and ranges.
foreach(t test_math test_quat test_rk4 test_kf test_static test_robust test_settings test_recover test_motion test_cal)
  add_executable(fusion_${t} ${t}.cpp)
  target_link_libraries(fusion_${t} PRIVATE upright_fusion Eigen3::Eigen)
  add_test(NAME fusion.${t} COMMAND fusion_${t})
  set_tests_properties(fusion.${t} PROPERTIES LABELS unit)
endforeach()

# The fusion as the STM32F405 image builds it, without the 3-point RK4
# (fusion.h, FUSION_RK4_3POINT=0): its settings check refuses gyr_hold = 0.
# (That it computes the same bits for gyr_hold = 1 is what the qemu tests
# show: the image against upright-replay.)
set(_fusion_src fusion.c fusion_kf.c fusion_math.c fusion_quat.c)
list(TRANSFORM _fusion_src PREPEND ${PROJECT_SOURCE_DIR}/fusion/)
add_library(upright_fusion_hold STATIC ${_fusion_src})
target_include_directories(upright_fusion_hold PUBLIC ${PROJECT_SOURCE_DIR}/fusion)
target_compile_definitions(upright_fusion_hold PUBLIC FUSION_RK4_3POINT=0)
target_link_libraries(upright_fusion_hold PUBLIC upright_hal PRIVATE upright_warnings)
add_executable(fusion_test_settings_hold test_settings.cpp)
target_link_libraries(fusion_test_settings_hold PRIVATE upright_fusion_hold)
add_test(NAME fusion.test_settings_hold COMMAND fusion_test_settings_hold)
set_tests_properties(fusion.test_settings_hold PROPERTIES LABELS unit)
