# control/: balance law and safety supervisor (firmware code).
add_library(upright_control STATIC ctl_balance.c ctl_supervisor.c)
target_include_directories(upright_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(upright_control PRIVATE upright_warnings)
if(UPRIGHT_TARGET STREQUAL "stm32f405")
  # Flash over speed on the MCU (issue 4: fusion + control <= 8 KB): no
  # block reordering for branch prediction, no extra scheduling passes.
  # Code layout only: the same operations, the same float results.
  target_compile_options(upright_control PRIVATE -fno-reorder-blocks -fno-expensive-optimizations -fno-schedule-insns2)
endif()
