# SPDX-License-Identifier: Apache-2.0
# The parameter store (firmware/app/fw_store.h) on the host's NOR flash in
# RAM, and the firmware applying what it loads.
add_executable(test_store test_store.c)
target_link_libraries(test_store PRIVATE upright_sim upright_app upright_hal_host m)
add_test(NAME test_store COMMAND test_store)
set_tests_properties(test_store PROPERTIES LABELS "unit" TIMEOUT 60)

# The store command over CAN (firmware/telemetry) on the firmware step.
add_executable(test_store_can test_store_can.c)
target_link_libraries(test_store_can PRIVATE upright_telemetry upright_app upright_hal_host m)
add_test(NAME test_store_can COMMAND test_store_can)
set_tests_properties(test_store_can PROPERTIES LABELS "unit" TIMEOUT 60)

# The store as a file (upright-linux --store).
add_executable(test_store_file test_store_file.c)
target_link_libraries(test_store_file PRIVATE upright_app upright_hal_host m)
add_test(NAME test_store_file COMMAND test_store_file)
set_tests_properties(test_store_file PROPERTIES LABELS "unit" TIMEOUT 60)

# upright-store's command line.
if(TARGET upright-store)
  add_test(NAME upright_store_cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_store_cli.sh $<TARGET_FILE:upright-store>)
  set_tests_properties(upright_store_cli PROPERTIES LABELS unit TIMEOUT 30)
endif()

# upright-canmon --upload against the firmware's CAN handler (in-memory link).
add_executable(test_upload test_upload.c ${PROJECT_SOURCE_DIR}/tools/canmon/upload.c)
target_include_directories(test_upload PRIVATE ${PROJECT_SOURCE_DIR}/tools/canmon)
target_link_libraries(test_upload PRIVATE upright_store_params upright_telemetry upright_app upright_hal_host m)
add_test(NAME test_upload COMMAND test_upload)
set_tests_properties(test_upload PROPERTIES LABELS "unit" TIMEOUT 60)

# The block parser and the parameter-file binding on mutated input, with
# their invariants (a seeded campaign; also a libFuzzer entry point).
add_executable(fuzz_store fuzz_store.c)
target_compile_definitions(fuzz_store PRIVATE FUZZ_STORE_STANDALONE)
target_link_libraries(fuzz_store PRIVATE upright_store_params upright_app m)
add_test(NAME store_parser_mutations COMMAND fuzz_store)
set_tests_properties(store_parser_mutations PROPERTIES LABELS "unit" TIMEOUT 120)
