# One GoogleTest binary per area; each test case is its own CTest test.
function(er_test_area area)
  file(GLOB SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*.cpp)
  if(NOT SRC)
    return()
  endif()
  add_executable(test_${area} ${SRC})
  target_link_libraries(test_${area} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
  target_compile_definitions(test_${area} PRIVATE
    ER_SOURCE_DIR="${PROJECT_SOURCE_DIR}" ER_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
    ER_BIN_DIR="${PROJECT_BINARY_DIR}/bin")
  if(CMAKE_CROSSCOMPILING_EMULATOR)
    # The tests start rigd themselves: behind the same emulator (tests/firmware/test_util.h).
    list(JOIN CMAKE_CROSSCOMPILING_EMULATOR "|" emulator)
    target_compile_definitions(test_${area} PRIVATE ER_TEST_EMULATOR="${emulator}")
  endif()
  # Under emulation discovery runs each binary through qemu: more time.
  gtest_discover_tests(test_${area} DISCOVERY_TIMEOUT 120 PROPERTIES LABELS ${area})
endfunction()

er_test_area(common er_common)
er_test_area(hal er_hal er_hal_sim)
if(TARGET er_raycast)
  # The simulated line-laser test holds profiles against a ray-cast truth; the board test
  # detects the rendered board with OpenCV and projects its corners with cv::projectPoints.
  find_package(OpenCV REQUIRED COMPONENTS core imgproc calib3d aruco)
  target_link_libraries(test_hal PRIVATE er_raycast opencv_core opencv_imgproc opencv_calib3d opencv_aruco)
endif()
er_test_area(firmware er_firmware er_hal_sim er_asio)
if(NOT ER_BOARD_ONLY)
  er_test_area(dataset er_dataset)
  er_test_area(host er_host_receive er_host_info er_dataset er_asio er_host_report er_hal_sim)
  er_test_area(eigen er_host_eigen)
  er_test_area(reconstruct er_host_reconstruct er_host_hull er_host_import er_host_info er_hal_sim er_dataset
               Open3D::Open3D)
  er_test_area(cells er_host_synth er_host_cells er_hal_sim er_dataset)
  er_test_area(align er_host_align er_hal_sim er_dataset opencv_calib3d)
  er_test_area(calibrate er_host_calibrate opencv_imgcodecs)
  # The exports read back by their reference tools (colmap, node's gltf-validator: scripts/deps).
  er_test_area(export er_host_export er_host_import er_host_synth er_host_cells er_hal_sim er_dataset Open3D::Open3D
               opencv_core opencv_imgcodecs)
  er_test_area(integration er_firmware er_host_receive er_host_info er_dataset er_hal_sim er_asio)
endif()

# Kernel-driver tests (tests/kernel/): guest_tests runs inside a QEMU guest against real drivers
# (gpio-sim, vivid, an 8250 UART); CTest runs each group through run-tier.sh under the label
# "kernel". A group skips (exit 77) when QEMU or the guest's packages cannot be had.
file(GLOB ER_GUEST_TEST_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/kernel/guest/*.cpp)
add_executable(guest_tests ${ER_GUEST_TEST_SRC})
target_link_libraries(guest_tests PRIVATE er_hal_gpiod er_hal_drivers er_hal_serial er_hal_grbl
                      er_hal_v4l2 GTest::gtest GTest::gtest_main)
# The index-sensor emulator, run in the guest beside rigd by the scan group.
add_executable(guest_index_emu ${CMAKE_CURRENT_SOURCE_DIR}/kernel/guest-tools/index_emu.cpp)
target_include_directories(guest_index_emu PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(guest_index_emu PRIVATE Threads::Threads)
add_executable(grbl_sim_host ${CMAKE_CURRENT_SOURCE_DIR}/kernel/host/grbl_sim_host.cpp)
target_link_libraries(grbl_sim_host PRIVATE er_hal_sim)
foreach(group gpio v4l2 serial scan)
  add_test(NAME kernel.${group}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/kernel/run-tier.sh ${group} ${PROJECT_BINARY_DIR}/bin)
  # RUN_SERIAL: the guest's timing checks should not compete with the other tests for 2 cores.
  set_tests_properties(kernel.${group} PROPERTIES LABELS kernel SKIP_RETURN_CODE 77
                       TIMEOUT 1800 RUN_SERIAL TRUE)
endforeach()
