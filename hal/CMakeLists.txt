# er_hal: the device interfaces (headers in this folder) and the generic drivers built on digital
# lines (stepper table, light, button). Backends live in parallel folders; the factory
# (rig_devices.cpp) picks them at run time from the rig-config.
file(GLOB ER_HAL_DRIVERS_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/drivers/*.cpp)
add_library(er_hal_drivers ${ER_HAL_DRIVERS_SRC})
target_link_libraries(er_hal_drivers PUBLIC er_common)

# The simulated backend: always built.
file(GLOB ER_HAL_SIM_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sim/*.cpp)
add_library(er_hal_sim ${ER_HAL_SIM_SRC})
target_link_libraries(er_hal_sim PUBLIC er_common er_hal_drivers)
if(ER_WITH_SIM_RENDERER)
  # The renderer and its object loaders come together: Embree, tinyobjloader, libpng; OpenCV's
  # aruco draws the calibration board's pattern (never in a board build: no renderer there).
  find_package(tinyobjloader REQUIRED)
  find_package(PNG REQUIRED)
  find_package(OpenCV REQUIRED COMPONENTS core aruco)
  target_link_libraries(er_hal_sim PRIVATE er_raycast tinyobjloader::tinyobjloader PNG::PNG Threads::Threads
                        opencv_core opencv_aruco)
  target_compile_definitions(er_hal_sim PRIVATE ER_HAVE_EMBREE=1)
endif()

# Real backends: GPIO lines over libgpiod's C++ bindings, serial ports over libserial, and the
# GRBL motion-board table over any hal::SerialPort (Debian: libgpiod-dev, libserial-dev).
# libgpiod 1.6 (Debian 12) and 2 (Debian 13) have different C++ APIs: one adapter each, the one
# for the version pkg-config finds.
pkg_check_modules(GPIODCXX REQUIRED IMPORTED_TARGET libgpiodcxx)
pkg_check_modules(LIBSERIAL REQUIRED IMPORTED_TARGET libserial)
if(GPIODCXX_VERSION VERSION_GREATER_EQUAL 2)
  set(ER_GPIOD_LINE gpiod/gpiod2_line.cpp)
else()
  set(ER_GPIOD_LINE gpiod/gpiod_line.cpp)
endif()
message(STATUS "GPIO lines: libgpiod ${GPIODCXX_VERSION} (${ER_GPIOD_LINE})")
add_library(er_hal_gpiod gpiod/gpiod_request.cpp ${ER_GPIOD_LINE})
target_link_libraries(er_hal_gpiod PUBLIC er_common PkgConfig::GPIODCXX)
file(GLOB ER_HAL_SERIAL_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/serial/*.cpp)
add_library(er_hal_serial ${ER_HAL_SERIAL_SRC})
target_link_libraries(er_hal_serial PUBLIC er_common PRIVATE PkgConfig::LIBSERIAL)
file(GLOB ER_HAL_GRBL_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/grbl/*.cpp)
add_library(er_hal_grbl ${ER_HAL_GRBL_SRC})
target_link_libraries(er_hal_grbl PUBLIC er_common)

# Camera backends. V4L2 needs only the kernel headers; MJPG frames are decoded with libjpeg when
# it is there (Debian: libjpeg-dev). libcamera (Debian: libcamera-dev, 0.0.3 in bookworm) is built
# when pkg-config finds it; without it the factory reports the backend as not built.
find_package(JPEG)
if(JPEG_FOUND)
  target_link_libraries(er_hal_drivers PRIVATE JPEG::JPEG)
  target_compile_definitions(er_hal_drivers PRIVATE ER_HAVE_JPEG=1)
endif()
file(GLOB ER_HAL_V4L2_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/v4l2/*.cpp)
add_library(er_hal_v4l2 ${ER_HAL_V4L2_SRC})
target_link_libraries(er_hal_v4l2 PUBLIC er_common er_hal_drivers)
# The libcamera backend's decisions need no libcamera, so they are built (and tested) always.
add_library(er_hal_libcamera_logic libcamera/libcamera_logic.cpp)
target_link_libraries(er_hal_libcamera_logic PUBLIC er_common)
pkg_check_modules(LIBCAMERA IMPORTED_TARGET libcamera)
if(LIBCAMERA_FOUND)
  add_library(er_hal_libcamera libcamera/libcamera_camera.cpp)
  target_link_libraries(er_hal_libcamera PUBLIC er_common er_hal_drivers er_hal_libcamera_logic
                        PRIVATE PkgConfig::LIBCAMERA)
  # ExposureTimeMode / AnalogueGainMode (libcamera 0.4 and later, where AeEnable alone leaves
  # them automatic): asked of the headers, not inferred from a version number.
  include(CheckCXXSourceCompiles)
  set(CMAKE_REQUIRED_INCLUDES ${LIBCAMERA_INCLUDE_DIRS})
  set(CMAKE_REQUIRED_FLAGS "-std=c++20")
  check_cxx_source_compiles("#include <libcamera/control_ids.h>
    int main() { return libcamera::controls::ExposureTimeModeManual +
                        libcamera::controls::AnalogueGainModeManual +
                        static_cast<int>(libcamera::controls::ExposureTimeMode.id()); }"
    ER_LIBCAMERA_HAS_MODE_CONTROLS)
  unset(CMAKE_REQUIRED_INCLUDES)
  unset(CMAKE_REQUIRED_FLAGS)
  if(ER_LIBCAMERA_HAS_MODE_CONTROLS)
    target_compile_definitions(er_hal_libcamera PRIVATE ER_LIBCAMERA_HAS_MODE_CONTROLS=1)
  endif()
endif()

add_library(er_hal rig_devices.cpp)
target_link_libraries(er_hal PUBLIC er_common er_hal_drivers PRIVATE er_hal_sim
                      er_hal_gpiod er_hal_serial er_hal_grbl er_hal_v4l2 er_hal_libcamera_logic)
if(LIBCAMERA_FOUND)
  target_link_libraries(er_hal PRIVATE er_hal_libcamera)
  target_compile_definitions(er_hal PRIVATE ER_HAVE_LIBCAMERA=1)
endif()

# A board built without an optional library lacks its backend; rigd --check-config then refuses a
# rig-config that names it (hal::CheckBackendsBuilt). Said here too, before anyone installs it.
set(ER_MISSING_BACKENDS "")
if(NOT LIBCAMERA_FOUND)
  list(APPEND ER_MISSING_BACKENDS "the libcamera camera (libcamera-dev)")
endif()
if(NOT JPEG_FOUND)
  list(APPEND ER_MISSING_BACKENDS "MJPG decoding (libjpeg-dev)")
endif()
if(ER_MISSING_BACKENDS)
  list(JOIN ER_MISSING_BACKENDS ", " ER_MISSING_TEXT)
  message(WARNING "This build has no ${ER_MISSING_TEXT}: a rig-config that needs them fails "
                  "rigd --check-config. Install the packages and configure again (docs/board.md).")
endif()
