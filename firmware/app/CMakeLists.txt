# firmware/app: the fixed-rate step (library upright_app), used by every
# target's main, upright-sim, upright-replay and the Linux build.
add_library(upright_app STATIC fw_app.c fw_params.c)
target_include_directories(upright_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(upright_app PUBLIC upright_fusion upright_control upright_hal PRIVATE upright_warnings)
