# Host backend: virtual clock, recorded-trace and simulated IMU sources,
# in-memory motor/GPIO/CAN/watchdog, and the ICM-20948 register model.
file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_library(upright_hal_host STATIC ${_src})
target_include_directories(upright_hal_host PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(upright_hal_host PUBLIC upright_hal upright_warnings)
