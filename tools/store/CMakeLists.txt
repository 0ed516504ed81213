# upright-store: parameter store blocks (firmware/app/fw_store.h) on the host.
add_executable(upright-store upright_store.c)
target_link_libraries(upright-store PRIVATE upright_app upright_hal_host upright_warnings m)
set_target_properties(upright-store PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
