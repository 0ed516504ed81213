# SPDX-License-Identifier: Apache-2.0
# tools/bench/qemu-bench judges its targets only over runs that worked
# (a fake run-qemu stands in for QEMU: no emulator needed).
add_test(NAME bench_qemu_bench_failed_runs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_qemu_bench.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(bench_qemu_bench_failed_runs PROPERTIES LABELS "unit" TIMEOUT 60)
