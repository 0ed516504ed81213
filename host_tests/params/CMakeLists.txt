# SPDX-License-Identifier: Apache-2.0
# The README's parameter reference is the generator's output
# (tools/params): the check, and a self-test that the check sees a changed
# cell, a missing row and an extra row.
add_test(NAME params_readme_current
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/params/readme_section.py $<TARGET_FILE:upright-params>
          ${PROJECT_SOURCE_DIR}/README.md)
set_tests_properties(params_readme_current PROPERTIES LABELS unit)
add_test(NAME params_readme_detects_drift
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/params/readme_section.py --self-test $<TARGET_FILE:upright-params>
          ${PROJECT_SOURCE_DIR}/README.md)
set_tests_properties(params_readme_detects_drift PROPERTIES LABELS unit)
