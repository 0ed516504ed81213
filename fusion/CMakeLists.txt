# SPDX-License-Identifier: Apache-2.0
# fusion/: the attitude core. Plain C11, single precision, no heap, no libm.
add_library(upright_fusion STATIC fusion.c fusion_cal.c fusion_kf.c fusion_math.c fusion_quat.c)
target_include_directories(upright_fusion PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# upright_hal: hal/hal_status.h, the error convention (nothing else of hal/).
target_link_libraries(upright_fusion PUBLIC upright_hal PRIVATE upright_warnings)
if(UPRIGHT_TARGET STREQUAL "stm32f405")
  # The MCU image is built for size (plain -Os, like the rest of the image,
  # no per-file flags): the fusion step stays within its 1500-instruction
  # budget because the Kalman work is spread over the samples of a Kalman
  # period (fusion.c, kf_phase). UPRIGHT_FUSION_OPT overrides it for
  # experiments (e.g. -O2: about 25 % fewer instructions per step for 1.5x
  # the flash). Same bits either way (-ffp-contract=off).
  # Without the 3-point RK4 (fusion.h, FUSION_RK4_3POINT): the image's IMU
  # delivers mean rates (gyr_hold = 1); gyr_hold = 0 is refused there.
  target_compile_definitions(upright_fusion PUBLIC FUSION_RK4_3POINT=0)
  set(UPRIGHT_FUSION_OPT "" CACHE STRING "optimisation flag of fusion/ on the MCU (empty: the image's -Os)")
  if(UPRIGHT_FUSION_OPT)
    target_compile_options(upright_fusion PRIVATE ${UPRIGHT_FUSION_OPT})
  endif()
endif()

# The fusion's own benchmark image for the emulated MCU
# (tools/bench/m4_fusion_bench.c; tools/bench/qemu-bench runs it): the
# instructions per fusion_step with odometry, slip rejection and a start in
# motion, which the firmware image's traces do not exercise.
if(UPRIGHT_TARGET STREQUAL "stm32f405" AND UPRIGHT_EMU)
  add_executable(upright-m4-fusion-bench ${PROJECT_SOURCE_DIR}/tools/bench/m4_fusion_bench.c
                 ${PROJECT_SOURCE_DIR}/firmware/stm32f405/startup.c)
  set_target_properties(upright-m4-fusion-bench PROPERTIES SUFFIX .elf)
  target_link_libraries(upright-m4-fusion-bench PRIVATE upright_fusion upright_hal_stm32f405 upright_warnings)
  target_link_options(upright-m4-fusion-bench PRIVATE -T${PROJECT_SOURCE_DIR}/firmware/stm32f405/stm32f405.ld)
endif()
