# SPDX-License-Identifier: Apache-2.0
# Replay tests: the trace reader and binary trace files (label unit), the
# upright-replay command line and the real-data BROAD excerpts (label replay).
set(_tmp ${CMAKE_CURRENT_BINARY_DIR}/tmp)
file(MAKE_DIRECTORY ${_tmp})

add_executable(test_trace_csv test_trace_csv.c)
target_link_libraries(test_trace_csv PRIVATE upright_hal_host upright_warnings)
foreach(c parse permuted no_mag missing_column malformed time gzip binary format binary_defined nul wheel_v
          gzip_zlib long_time)
  file(MAKE_DIRECTORY ${_tmp}/${c})
  add_test(NAME trace_csv.${c} COMMAND test_trace_csv ${c} ${_tmp}/${c})
  set_tests_properties(trace_csv.${c} PROPERTIES LABELS unit TIMEOUT 60)
endforeach()

# upright-replay / trace2bin / bin2csv command lines (label replay).
set(_bin ${CMAKE_BINARY_DIR}/bin)
set(_data ${CMAKE_CURRENT_SOURCE_DIR}/../data)
foreach(c bad_token field_count missing_column empty_file header_only nan_overrange
          time_backwards gzip_stdin permuted config binary progress output_safety nul_byte gzip_no_program
          long_trace bin_reserved vehicle)
  add_test(NAME replay_cli.${c}
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_replay_cli.py ${_bin} ${_data} ${_tmp}/cli_${c} ${c})
  set_tests_properties(replay_cli.${c} PROPERTIES LABELS replay TIMEOUT 120 SKIP_RETURN_CODE 77)
endforeach()

# Real data: RMSE limits on the BROAD excerpts and the bit-for-bit golden output.
foreach(c rmse_02 rmse_21 golden_02)
  add_test(NAME replay.${c}
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_replay_data.py ${_bin} ${_data} ${c})
  set_tests_properties(replay.${c} PROPERTIES LABELS replay TIMEOUT 120)
endforeach()

# The vehicle targets (issue 12) on simulated rides, a start in motion, slip
# and lift (tools/bench/vehicle-bench's traces and scoring, shorter runs).
if(TARGET upright-sim)
  foreach(c rides start slip)
    file(MAKE_DIRECTORY ${_tmp}/vehicle_${c})
    add_test(NAME replay.vehicle_${c}
      COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_vehicle.py $<TARGET_FILE:upright-replay>
              $<TARGET_FILE:upright-sim> ${_tmp}/vehicle_${c} ${c})
    set_tests_properties(replay.vehicle_${c} PROPERTIES LABELS replay TIMEOUT 120)
  endforeach()
endif()

# The BROAD error metric of tools/eval against closed-form cases (label unit).
add_test(NAME broad_metric COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_broad_metric.py)
set_tests_properties(broad_metric PROPERTIES LABELS unit TIMEOUT 60)
