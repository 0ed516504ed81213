# control/: balance law and safety supervisor (firmware code).
add_library(upright_control STATIC ctl_balance.c ctl_supervisor.c ctl_settings.c)
target_include_directories(upright_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(upright_control PRIVATE upright_warnings)
if(UPRIGHT_TARGET STREQUAL "stm32f405")
  # Flash over speed on the MCU (issue 4: fusion + control <= 8 KB): no
  # block reordering for branch prediction, no extra scheduling passes.
  # Code layout only: the same operations, the same float results.
  target_compile_options(upright_control PRIVATE -fno-reorder-blocks -fno-expensive-optimizations -fno-schedule-insns2)
  # Per file, the pass settings that give the smallest code with GCC 12
  # (found by measuring each; control -42 B). Also code layout only: no
  # pass here reorders float operations (-ffp-contract=off, no
  # -ffast-math), -frename-registers only renames, and -fno-strict-aliasing
  # only makes the compiler assume more aliasing, never less.
  set_source_files_properties(ctl_balance.c PROPERTIES COMPILE_OPTIONS
    "-fno-forward-propagate;-fno-ssa-phiopt;-frename-registers")
  set_source_files_properties(ctl_supervisor.c PROPERTIES COMPILE_OPTIONS
    "-fno-strict-aliasing;-fno-tree-dominator-opts;-fno-tree-coalesce-vars")
endif()
