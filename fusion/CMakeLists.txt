# fusion/: the attitude core. Plain C11, single precision, no heap, no libm.
add_library(upright_fusion STATIC fusion.c fusion_kf.c fusion_math.c fusion_quat.c)
target_include_directories(upright_fusion PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(upright_fusion PRIVATE upright_warnings)
if(UPRIGHT_TARGET STREQUAL "stm32f405")
  # The MCU image is built for size (-Os), but the fusion step is the hot
  # path: at -O2 with its small loops unrolled it runs in at most ~1000
  # Cortex-M4 instructions instead of ~1550, for ~4 KB more flash (the
  # STM32F405 has 1 MB). Same bits either way (-ffp-contract=off).
  set(UPRIGHT_FUSION_OPT "-O2" CACHE STRING "optimisation flag of fusion/ on the MCU")
  target_compile_options(upright_fusion PRIVATE ${UPRIGHT_FUSION_OPT})
endif()
