# SPDX-License-Identifier: Apache-2.0
# Resource bounds of the firmware code on the host: no heap.
add_executable(test_no_heap test_no_heap.c)
target_link_libraries(test_no_heap PRIVATE upright_sim upright_telemetry upright_hal_host m
  "-Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=free")
add_test(NAME bounds_no_heap COMMAND test_no_heap)
set_tests_properties(bounds_no_heap PROPERTIES LABELS "unit" TIMEOUT 60)
