# SPDX-License-Identifier: Apache-2.0
# host_tests/fuzz: libFuzzer targets, ctest label fuzz. Built only with
# UPRIGHT_FUZZ=ON, which the preset host-fuzz sets: clang, the whole build
# with ASan + UBSan (float-cast-overflow included, no recovery) and
# coverage instrumentation (-fsanitize=fuzzer-no-link); the targets link
# libFuzzer. Each ctest runs one target for a fixed number of inputs from
# its seed corpus (corpus/<target>/), -max_total_time as a hang guard only;
# tools/fuzz does the long runs. See README.md in this folder.
option(UPRIGHT_FUZZ "Build the libFuzzer targets (clang; preset host-fuzz)" OFF)
if(NOT UPRIGHT_FUZZ)
  return()
endif()
if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "UPRIGHT_FUZZ needs clang's libFuzzer: use the host-fuzz preset")
endif()

set(_corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
add_custom_target(fuzz)

# upright_fuzz(NAME RUNS SOURCES...): the target, and its ctest of RUNS
# inputs (chosen for about 30-60 s on the CI machine's 2 cores).
function(upright_fuzz name runs)
  add_executable(${name} ${ARGN})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE upright_warnings m)
  add_dependencies(fuzz ${name})
  if(runs GREATER 0)
    add_test(NAME ${name}
      COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run-fuzz $<TARGET_FILE:${name}> ${_corpus}/${name}
              ${CMAKE_CURRENT_BINARY_DIR}/work/${name} ${runs})
    set_tests_properties(${name} PROPERTIES LABELS fuzz TIMEOUT 150)
  endif()
endfunction()

upright_fuzz(fuzz_trace_csv 500000 fuzz_trace_csv.c)
target_link_libraries(fuzz_trace_csv PRIVATE upright_hal_host)

upright_fuzz(fuzz_trace_bin 600000 fuzz_trace_bin.c)
target_link_libraries(fuzz_trace_bin PRIVATE upright_hal_host)

upright_fuzz(fuzz_candump 800000 fuzz_candump.c ${PROJECT_SOURCE_DIR}/tools/canmon/candump.c)
target_include_directories(fuzz_candump PRIVATE ${PROJECT_SOURCE_DIR}/tools/canmon)

upright_fuzz(fuzz_tlm_cmd 100000 fuzz_tlm_cmd.c)
target_link_libraries(fuzz_tlm_cmd PRIVATE upright_telemetry upright_app upright_hal_host)

upright_fuzz(fuzz_fusion 500000 fuzz_fusion.c)
target_link_libraries(fuzz_fusion PRIVATE upright_fusion upright_app)

# The fusion with every setting drawn from its accepted range.
upright_fuzz(fuzz_fusion_settings 300000 fuzz_fusion.c)
target_compile_definitions(fuzz_fusion_settings PRIVATE FUZZ_SETTINGS=1)
target_link_libraries(fuzz_fusion_settings PRIVATE upright_fusion upright_app)
