# SPDX-License-Identifier: Apache-2.0
# The fault campaign (tools/sim/sim_faults.h): one ctest per scenario, label
# faults. Each fails when its scenario fails (upright-faults exit status).
set(_faults
  nan_each_axis inf_each_axis denormal_each_axis huge_each_axis
  stuck_gyro stuck_acc stuck_mag saturation spikes burst
  drop_1 drop_10 drop_100 dup_timestamps out_of_order clock_restart
  bus_nack bus_timeout wrong_identity shock_16g mag_disturbance gyro_bias_step
  overrun overrun_long driver_fault_line brownout watchdog_expiry
  can_bus_off cmd_flood_malformed cmd_replay param_refused pickup wheel_slip)
foreach(f ${_faults})
  add_test(NAME faults_${f} COMMAND upright-faults --seed 7 ${f})
  set_tests_properties(faults_${f} PROPERTIES LABELS "faults" TIMEOUT 60)
endforeach()
# The list above is the campaign's own: a scenario added in C and not here
# (or the other way round) fails this test.
string(REPLACE ";" " " _names "${_faults}")
add_test(NAME faults_list_complete COMMAND sh -c
  "test \"$(\"$0\" --list | cut -d' ' -f1 | tr '\\n' ' ')\" = \"$1 \"" $<TARGET_FILE:upright-faults> "${_names}")
set_tests_properties(faults_list_complete PROPERTIES LABELS "faults" TIMEOUT 30)
# upright-faults --trace-dir (tools/bench/qemu-faults-bench's input).
add_test(NAME faults_trace_dir COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_trace_dir.sh $<TARGET_FILE:upright-faults>
                                       $<TARGET_FILE:upright-bin2csv>)
set_tests_properties(faults_trace_dir PROPERTIES LABELS "faults" TIMEOUT 60)
