# SPDX-License-Identifier: Apache-2.0
# Style rules that CI checks: the tree is clang-formatted (.clang-format,
# tools/format-check) and every source file has its SPDX licence line
# (tools/spdx); no function of fusion/ control/ firmware/ hal/ is over 60
# lines without a "Long function:" reason (tools/fnlen, which prints the
# longest of each folder). Each test also shows that its tool fails on a
# bad file.
add_test(NAME style_clang_format COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_style.sh format ${PROJECT_SOURCE_DIR})
add_test(NAME style_spdx COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_style.sh spdx ${PROJECT_SOURCE_DIR})
add_test(NAME style_fnlen COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_style.sh fnlen ${PROJECT_SOURCE_DIR})
set_tests_properties(style_clang_format style_spdx style_fnlen PROPERTIES LABELS "unit" TIMEOUT 300)
