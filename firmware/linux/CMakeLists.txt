# firmware/linux: upright-linux, the firmware on an embedded Linux board
# (hal/linux backend), with --sim from the vehicle simulation (tools/sim,
# library upright_sim_model) when that library is part of the build.
find_package(Threads REQUIRED)
add_executable(upright-linux main.c)
target_link_libraries(upright-linux PRIVATE upright_app upright_telemetry upright_hal_linux upright_hal_host upright_store_params upright_icm20948
  upright_warnings m Threads::Threads)
if(UPRIGHT_LINUX_STATIC)
  target_link_options(upright-linux PRIVATE -static)
endif()

# upright_sim_model is defined in tools/, which is configured after
# firmware/: decide at the end of the configuration.
function(upright_linux_add_sim)
  if(TARGET upright_sim_model)
    target_sources(upright-linux PRIVATE ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/fw_linux_sim.c)
    target_link_libraries(upright-linux PRIVATE upright_sim_model)
    target_compile_definitions(upright-linux PRIVATE UPRIGHT_LINUX_SIM=1)
  else()
    message(STATUS "upright-linux: no upright_sim_model target, --sim not available")
  endif()
endfunction()
cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL upright_linux_add_sim)
