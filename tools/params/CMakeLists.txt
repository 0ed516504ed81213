# SPDX-License-Identifier: Apache-2.0
# upright-params: prints the firmware's parameter table (fw_params.h) as the
# README's parameter reference; readme_section.py checks (ctest) or updates
# the README's generated section from it.
add_executable(upright-params upright_params.c)
target_link_libraries(upright-params PRIVATE upright_app upright_warnings)
set_target_properties(upright-params PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# The README check is a test in host_tests/params.
