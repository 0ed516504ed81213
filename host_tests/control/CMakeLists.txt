# SPDX-License-Identifier: Apache-2.0
# Unit tests of control/ (balance law, supervisor, settings tables).
foreach(t test_ctl_balance test_ctl_supervisor test_ctl_settings)
  add_executable(${t} ${t}.c)
  target_link_libraries(${t} PRIVATE upright_control m)
  add_test(NAME ${t} COMMAND ${t})
  set_tests_properties(${t} PROPERTIES LABELS "unit" TIMEOUT 30)
endforeach()
