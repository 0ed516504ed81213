# SPDX-License-Identifier: Apache-2.0
# Static analysis (tools/analyse: cppcheck + its MISRA C:2012 addon, clang-tidy).
# analysis_planted (unit, seconds): the tool fails on a file with planted
# defects, names each one, and applies the deviation list, so a clean run
# means something. analysis_tree (label analysis, 1 to 7 min on 2 shared cores):
# the firmware paths have no unjustified finding. tools/check runs the tree as
# its own step, so the host test preset leaves the label out.
# Both configure the stm32f405 / stm32f405-qemu build folders when they do not
# exist yet, as qemu_build_images builds them: one at a time (on a fresh tree
# two cmake runs in one folder collide).
add_test(NAME analysis_planted COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_analysis.sh planted ${PROJECT_SOURCE_DIR})
set_tests_properties(analysis_planted PROPERTIES LABELS "unit" TIMEOUT 300 RESOURCE_LOCK stm32_build_dirs)
add_test(NAME analysis_tree COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_analysis.sh tree ${PROJECT_SOURCE_DIR})
set_tests_properties(analysis_tree PROPERTIES LABELS "analysis" TIMEOUT 1800 RESOURCE_LOCK stm32_build_dirs)
