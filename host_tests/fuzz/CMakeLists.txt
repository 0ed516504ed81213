# SPDX-License-Identifier: Apache-2.0
# host_tests/fuzz: libFuzzer targets, ctest label fuzz. Built only with
# UPRIGHT_FUZZ=ON, which the preset host-fuzz sets: clang, the whole build
# with ASan + UBSan (float-cast-overflow included, no recovery) and
# coverage instrumentation (-fsanitize=fuzzer-no-link); the targets link
# libFuzzer. Each ctest runs one target for FUZZ_SECONDS (60: issue 11's
# "at least 60 s in CI") from its seed corpus (corpus/<target>/) and fails
# only on a finding, never on the number of inputs (run-fuzz prints it);
# tools/fuzz does the long runs. See README.md in this folder.
option(UPRIGHT_FUZZ "Build the libFuzzer targets (clang; preset host-fuzz)" OFF)
if(NOT UPRIGHT_FUZZ)
  return()
endif()
if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "UPRIGHT_FUZZ needs clang's libFuzzer: use the host-fuzz preset")
endif()

# The numeric libraries and the telemetry packer without comparison
# tracing (-fsanitize-coverage=trace-cmp, which -fsanitize=fuzzer-no-link
# turns on): their integer compares are loop bounds and flags that guide no
# mutation, and tracing them took most of the time of the targets that run
# the fusion. Measured side by side, 20-30 s from the seeds on a loaded
# machine: fuzz_tlm_cmd 1121 -> 1925 inputs/s (cov 625 -> 636), fuzz_fusion
# 1857 -> 3788 (cov 324 both), fuzz_fusion_settings 390 -> 1075 (cov 360 ->
# 361; those two against a build with no tracing at all). Edge coverage,
# ASan and UBSan stay on everywhere; the parsers, the
# store and the command handling (fw_app, fw_params) keep the tracing.
foreach(_lib upright_fusion upright_control upright_telemetry)
  target_compile_options(${_lib} PRIVATE -fno-sanitize-coverage=trace-cmp)
endforeach()

set(_corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
add_custom_target(fuzz)

set(FUZZ_SECONDS 60 CACHE STRING "seconds of each fuzz target's ctest (label fuzz)")
if(NOT FUZZ_SECONDS MATCHES "^[1-9][0-9]*$")
  message(FATAL_ERROR "FUZZ_SECONDS must be a positive whole number of seconds, not '${FUZZ_SECONDS}'")
endif()

# upright_fuzz(NAME IN_CTEST SOURCES...): the target, and (IN_CTEST 1) its
# ctest of FUZZ_SECONDS. The inputs are at most 16384 bytes, or
# FUZZ_MAX_LEN_<NAME> (tools/fuzz's max_len_of says the same).
function(upright_fuzz name in_ctest)
  add_executable(${name} ${ARGN})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE upright_warnings m)
  add_dependencies(fuzz ${name})
  if(in_ctest)
    set(_max_len 16384)
    if(DEFINED FUZZ_MAX_LEN_${name})
      set(_max_len ${FUZZ_MAX_LEN_${name}})
    endif()
    add_test(NAME ${name}
      COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run-fuzz $<TARGET_FILE:${name}> ${_corpus}/${name}
              ${CMAKE_CURRENT_BINARY_DIR}/work/${name} ${FUZZ_SECONDS} ${_max_len})
    math(EXPR _limit "${FUZZ_SECONDS} + 90")
    set_tests_properties(${name} PROPERTIES LABELS fuzz TIMEOUT ${_limit})
  endif()
endfunction()

upright_fuzz(fuzz_trace_csv 1 fuzz_trace_csv.c)
target_link_libraries(fuzz_trace_csv PRIVATE upright_hal_host)

upright_fuzz(fuzz_trace_bin 1 fuzz_trace_bin.c)
target_link_libraries(fuzz_trace_bin PRIVATE upright_hal_host)

upright_fuzz(fuzz_candump 1 fuzz_candump.c ${PROJECT_SOURCE_DIR}/tools/canmon/candump.c)
target_include_directories(fuzz_candump PRIVATE ${PROJECT_SOURCE_DIR}/tools/canmon)

# 1 + 256 records of 11 bytes: up to 2048 steps (4 s) per input, each from
# a start state, so the rate stays near 2000 inputs/s as inputs grow.
set(FUZZ_MAX_LEN_fuzz_tlm_cmd 2817)
upright_fuzz(fuzz_tlm_cmd 1 fuzz_tlm_cmd.c)
target_link_libraries(fuzz_tlm_cmd PRIVATE upright_telemetry upright_app upright_hal_host)

upright_fuzz(fuzz_fusion 1 fuzz_fusion.c)
target_link_libraries(fuzz_fusion PRIVATE upright_fusion upright_app)

# The fusion with every setting drawn from its accepted range.
upright_fuzz(fuzz_fusion_settings 1 fuzz_fusion.c)
target_compile_definitions(fuzz_fusion_settings PRIVATE FUZZ_SETTINGS=1)
target_link_libraries(fuzz_fusion_settings PRIVATE upright_fusion upright_app)

upright_fuzz(fuzz_paramfile 1 fuzz_paramfile.c)
target_link_libraries(fuzz_paramfile PRIVATE upright_store_params)

upright_fuzz(fuzz_param_store 1 fuzz_param_store.c)
target_link_libraries(fuzz_param_store PRIVATE upright_app upright_hal_host)
