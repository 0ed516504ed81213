# tools/sim: upright-sim, the closed-loop simulation.
#   upright_sim_model: vehicle + IMU model (plain C, double), no firmware
#     dependency: upright-linux links it too.
#   upright_sim: in-memory HAL board + scenario runner + metrics (needs upright_app).
add_library(upright_sim_model STATIC sim_model.c)
target_include_directories(upright_sim_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(upright_sim_model PUBLIC upright_hal m PRIVATE upright_warnings)

add_library(upright_sim STATIC sim_board.c sim_run.c)
target_include_directories(upright_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(upright_sim PUBLIC upright_sim_model upright_app upright_hal m PRIVATE upright_warnings)

add_executable(upright-sim sim_main.c)
target_compile_definitions(upright-sim PRIVATE UPRIGHT_SIM_SRC_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(upright-sim PRIVATE upright_sim upright_paramload upright_warnings)
