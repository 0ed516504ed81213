# SPDX-License-Identifier: Apache-2.0
# upright-store: parameter store blocks (firmware/app/fw_store.h) on the host.
# store_params (a parameter file bound to fw_config_t) is in firmware/app:
# upright-linux --params uses it too, and firmware includes nothing of tools/.

add_executable(upright-store upright_store.c)
target_link_libraries(upright-store PRIVATE upright_store_params upright_app upright_hal_host upright_warnings m)
set_target_properties(upright-store PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
