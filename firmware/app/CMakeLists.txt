# firmware/app: the fixed-rate step (library upright_app), used by every
# target's main, upright-sim, upright-replay and the Linux build.
add_library(upright_app STATIC fw_app.c fw_params.c fw_store.c)
target_include_directories(upright_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(upright_app PUBLIC upright_fusion upright_control upright_hal PRIVATE upright_warnings)

# The parameter file format (fw_paramfile.h): parser and writer, no heap,
# no stdio. Its own library so that host tools link only it.
add_library(upright_paramfile STATIC fw_paramfile.c)
target_include_directories(upright_paramfile PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(upright_paramfile PRIVATE upright_warnings)
