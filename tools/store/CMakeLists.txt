# upright-store: parameter store blocks (firmware/app/fw_store.h) on the host,
# and store_params: a parameter file bound to fw_config_t (also used by
# upright-linux --params and upright-canmon --upload).
add_library(upright_store_params STATIC store_params.c)
target_include_directories(upright_store_params PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(upright_store_params PUBLIC upright_app upright_paramfile PRIVATE upright_warnings m)

add_executable(upright-store upright_store.c)
target_link_libraries(upright-store PRIVATE upright_store_params upright_app upright_hal_host upright_warnings m)
set_target_properties(upright-store PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
