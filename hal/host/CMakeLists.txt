# SPDX-License-Identifier: Apache-2.0
# Host backend: virtual clock, recorded-trace and simulated IMU sources,
# in-memory motor/GPIO/CAN/watchdog, flash, and the ICM-20948 register model
# (upright_hal_host_core); upright_hal_host adds the trace files
# (trace_csv.h, trace_bin.h), whose CSV reader inflates .gz input with zlib
# (zlib1g-dev). Statically linked programs that read no trace (upright-linux
# for the VM tests) link the core only: Debian's zlib is a shared library.
find_package(ZLIB REQUIRED)
file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
set(_trace ${CMAKE_CURRENT_SOURCE_DIR}/trace_csv.c ${CMAKE_CURRENT_SOURCE_DIR}/trace_bin.c)
list(REMOVE_ITEM _src ${_trace})
add_library(upright_hal_host_core STATIC ${_src})
target_include_directories(upright_hal_host_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(upright_hal_host_core PUBLIC upright_hal upright_warnings)
add_library(upright_hal_host STATIC ${_trace})
target_link_libraries(upright_hal_host PUBLIC upright_hal_host_core ZLIB::ZLIB)
