# SPDX-License-Identifier: Apache-2.0
# The SocketCAN part of hal/linux as its own library, upright_hal_linux_can
# (can_socket.c; no libgpiod), so that host tools use the same receive code
# as the firmware: included by hal/linux/CMakeLists.txt and by
# tools/canmon/CMakeLists.txt (the host build has no hal/linux otherwise).
if(NOT TARGET upright_hal_linux_can)
  add_library(upright_hal_linux_can STATIC ${CMAKE_CURRENT_LIST_DIR}/can_socket.c)
  target_include_directories(upright_hal_linux_can PUBLIC ${CMAKE_CURRENT_LIST_DIR})
  # hal_linux.h includes hall_speed.h (the Linux hall driver's state)
  target_link_libraries(upright_hal_linux_can PUBLIC upright_hal upright_hall_speed PRIVATE upright_warnings)
endif()
