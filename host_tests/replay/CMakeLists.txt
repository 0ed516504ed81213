# Replay tests: the trace reader and binary trace files (label unit), the
# upright-replay command line and the real-data BROAD excerpts (label replay).
set(_tmp ${CMAKE_CURRENT_BINARY_DIR}/tmp)
file(MAKE_DIRECTORY ${_tmp})

add_executable(test_trace_csv test_trace_csv.c)
target_link_libraries(test_trace_csv PRIVATE upright_hal_host upright_warnings)
foreach(c parse permuted no_mag missing_column malformed time gzip binary format)
  file(MAKE_DIRECTORY ${_tmp}/${c})
  add_test(NAME trace_csv.${c} COMMAND test_trace_csv ${c} ${_tmp}/${c})
  set_tests_properties(trace_csv.${c} PROPERTIES LABELS unit TIMEOUT 60)
endforeach()
