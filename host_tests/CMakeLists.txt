# SPDX-License-Identifier: Apache-2.0
# Host tests, one folder per module. Each folder's CMakeLists.txt adds its
# tests with ctest labels (unit, replay, sim, qemu, vm).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
file(GLOB _dirs LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT _dirs)
foreach(d ${_dirs})
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${d} AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${d}/CMakeLists.txt)
    add_subdirectory(${d})
  endif()
endforeach()
