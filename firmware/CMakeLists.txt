# er_firmware: spool, uplink, sequencer; rigd is main.cpp over it.
file(GLOB ER_FW_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER ER_FW_SRC EXCLUDE REGEX "/main\\.cpp$")
add_library(er_firmware ${ER_FW_SRC})
target_link_libraries(er_firmware PUBLIC er_common er_hal PRIVATE er_asio)

add_executable(rigd main.cpp)
target_link_libraries(rigd PRIVATE er_firmware CLI11::CLI11)
