# er_firmware: spool, uplink, sequencer; rigd is main.cpp over it.
file(GLOB ER_FW_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER ER_FW_SRC EXCLUDE REGEX "/main\\.cpp$")
add_library(er_firmware ${ER_FW_SRC})
target_link_libraries(er_firmware PUBLIC er_common er_hal PRIVATE er_asio)
# sd_notify readiness and watchdog (Debian: libsystemd-dev); without it the notifier is a no-op.
pkg_check_modules(SYSTEMD IMPORTED_TARGET libsystemd)
if(SYSTEMD_FOUND)
  target_link_libraries(er_firmware PRIVATE PkgConfig::SYSTEMD)
  target_compile_definitions(er_firmware PRIVATE ER_HAVE_SYSTEMD=1)
else()
  message(WARNING "libsystemd not found: rigd will not talk to systemd (sd_notify)")
endif()

add_executable(rigd main.cpp)
target_link_libraries(rigd PRIVATE er_firmware CLI11::CLI11)

# `cmake --install BUILD` puts rigd, its unit and an example config in place (docs/board.md).
include(GNUInstallDirs)
set(ER_SYSTEMD_UNIT_DIR "lib/systemd/system" CACHE STRING "where the rigd.service unit is installed")
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/systemd/rigd.service.in
               ${CMAKE_CURRENT_BINARY_DIR}/rigd.service @ONLY)
install(TARGETS rigd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/rigd.service DESTINATION ${ER_SYSTEMD_UNIT_DIR})
install(FILES ${PROJECT_SOURCE_DIR}/rig-config/pi-stepper.json
        DESTINATION ${CMAKE_INSTALL_SYSCONFDIR}/eigenrig RENAME rig.json.example)
# The calibration file the example names (nominal values until etex calibrate replaces it).
install(FILES ${PROJECT_SOURCE_DIR}/rig-config/pi-stepper-calibration.json
        DESTINATION ${CMAKE_INSTALL_SYSCONFDIR}/eigenrig)
