# Unit tests of control/ (balance law, supervisor).
foreach(t test_ctl_balance test_ctl_supervisor)
  add_executable(${t} ${t}.c)
  target_link_libraries(${t} PRIVATE upright_control m)
  add_test(NAME ${t} COMMAND ${t})
  set_tests_properties(${t} PROPERTIES LABELS "unit" TIMEOUT 30)
endforeach()
