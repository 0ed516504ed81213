# SPDX-License-Identifier: Apache-2.0
# hal/sim: the simulated board (host and Linux builds), library upright_hal_sim.
#   sim_model.h: the vehicle (two-wheeled inverted pendulum with a rider),
#     its IMU and its hall sensors (plain C, double precision: host code,
#     never on the MCU path);
#   sim_board.h: an in-memory hal_board_t (IMU source, motors, clock, GPIO,
#     watchdog, supply, odometry) that the caller fills from the model.
# Used by tools/sim (upright-sim), upright-linux --sim and the qemu tests'
# closed-loop ride (host_tests/qemu/qemu_simtrace.c).
add_library(upright_hal_sim STATIC sim_model.c sim_board.c)
target_include_directories(upright_hal_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(upright_hal_sim PUBLIC upright_hal m PRIVATE upright_warnings)
