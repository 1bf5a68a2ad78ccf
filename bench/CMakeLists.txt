# Benchmarks print figures (with a baseline measured in the same process); they are not tests.
file(GLOB BENCH_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${BENCH_SRC})
  get_filename_component(name ${src} NAME_WE)
  # A board build has the firmware's benchmark only (its per-step figures on the board's CPU).
  if(ER_BOARD_ONLY AND NOT name STREQUAL "bench_firmware")
    continue()
  endif()
  add_executable(${name} ${src})
  if(name STREQUAL "bench_firmware")
    # The firmware figures need only the firmware and the simulated devices.
    target_link_libraries(${name} PRIVATE er_firmware er_hal_sim er_asio CLI11::CLI11)
  else()
    target_link_libraries(${name} PRIVATE er_firmware er_host_receive er_host_eigen er_dataset er_asio CLI11::CLI11)
  endif()
  target_compile_definitions(${name} PRIVATE ER_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
# The JPEG baseline of scripts/bench-compression.
if(NOT ER_BOARD_ONLY)
  target_link_libraries(bench_baselines PRIVATE opencv_core opencv_imgproc opencv_imgcodecs)
endif()
