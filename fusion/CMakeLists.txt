# fusion/: the attitude core. Plain C11, single precision, no heap, no libm.
add_library(upright_fusion STATIC fusion.c fusion_cal.c fusion_kf.c fusion_math.c fusion_quat.c)
target_include_directories(upright_fusion PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(upright_fusion PRIVATE upright_warnings)
if(UPRIGHT_TARGET STREQUAL "stm32f405")
  # The MCU image is built for size (-Os) like the rest of the image: the
  # fusion step stays within its 1500-instruction budget because the Kalman
  # work is spread over the samples of a Kalman period (fusion.c, kf_phase).
  # UPRIGHT_FUSION_OPT overrides it for experiments (e.g. -O2: about 25 %
  # fewer instructions per step for 1.5x the flash). Same bits either
  # way (-ffp-contract=off).
  # No instruction scheduling after register allocation: it cost 44 B and
  # 19 instructions per worst-case step (it splits IT blocks and narrow
  # encodings). What it buys on the in-order Cortex-M4 (a hidden load-use
  # stall here and there) needs the board to measure (DWT cycles). Same bits.
  target_compile_options(upright_fusion PRIVATE -fno-schedule-insns2)
  # Per file, the GCC 12 passes whose absence gives smaller code here (found
  # by measuring each, as in control/: fusion -24 B, and the M4 fusion step
  # mean 1113 -> 1100 instructions). None reorders float operations
  # (-ffp-contract=off, no -ffast-math): the same bits. Re-measure after
  # big changes or another compiler.
  set_source_files_properties(fusion.c PROPERTIES COMPILE_OPTIONS "-fno-if-conversion")
  set_source_files_properties(fusion_kf.c PROPERTIES COMPILE_OPTIONS "-fno-tree-scev-cprop")
  set_source_files_properties(fusion_math.c PROPERTIES COMPILE_OPTIONS "-fno-gcse")
  # Without the 3-point RK4 (fusion.h, FUSION_RK4_3POINT): the image's IMU
  # delivers mean rates (gyr_hold = 1); gyr_hold = 0 is refused there.
  target_compile_definitions(upright_fusion PUBLIC FUSION_RK4_3POINT=0)
  set(UPRIGHT_FUSION_OPT "" CACHE STRING "optimisation flag of fusion/ on the MCU (empty: the image's -Os)")
  if(UPRIGHT_FUSION_OPT)
    target_compile_options(upright_fusion PRIVATE ${UPRIGHT_FUSION_OPT})
  endif()
endif()
