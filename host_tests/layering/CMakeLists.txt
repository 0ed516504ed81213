# SPDX-License-Identifier: Apache-2.0
# The include graph follows the layer order (tools/layers), and README.md's
# layer table (Architecture) matches the graph and the rule.
add_test(NAME layering_include_graph COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_layers.py ${PROJECT_SOURCE_DIR})
set_tests_properties(layering_include_graph PROPERTIES LABELS "unit" TIMEOUT 120)
