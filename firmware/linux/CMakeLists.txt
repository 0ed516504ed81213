# SPDX-License-Identifier: Apache-2.0
# firmware/linux: upright-linux, the firmware on an embedded Linux board
# (hal/linux backend), with --sim from the simulated vehicle (hal/sim).
find_package(Threads REQUIRED)
add_executable(upright-linux main.c)
target_link_libraries(upright-linux PRIVATE upright_app upright_telemetry upright_hal_linux upright_hal_host_core upright_store_params upright_icm20948
  upright_warnings m Threads::Threads)
if(UPRIGHT_LINUX_STATIC)
  target_link_options(upright-linux PRIVATE -static)
endif()

# --sim: the simulated vehicle of the HAL backend hal/sim (configured before
# firmware/, in every Linux build).
target_sources(upright-linux PRIVATE fw_linux_sim.c)
target_link_libraries(upright-linux PRIVATE upright_hal_sim)
target_compile_definitions(upright-linux PRIVATE UPRIGHT_LINUX_SIM=1)
