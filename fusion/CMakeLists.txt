# fusion/: the attitude core. Plain C11, single precision, no heap, no libm.
add_library(upright_fusion STATIC fusion.c fusion_kf.c fusion_math.c fusion_quat.c)
target_include_directories(upright_fusion PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(upright_fusion PRIVATE upright_warnings)
