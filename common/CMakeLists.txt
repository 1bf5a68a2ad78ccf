# er_common: what both programs share and the board build needs (no OpenCV, no host libraries).
file(GLOB ER_COMMON_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
set(ER_DATASET_SRC ${ER_COMMON_SRC})
list(FILTER ER_COMMON_SRC EXCLUDE REGEX "/(dataset[a-z_]*|poses|image_io|frame_photometry)\\.cpp$")
list(FILTER ER_DATASET_SRC INCLUDE REGEX "/(dataset[a-z_]*|poses|image_io|frame_photometry)\\.cpp$")

add_library(er_common ${ER_COMMON_SRC})
target_link_libraries(er_common
  PUBLIC nlohmann_json::nlohmann_json Eigen3::Eigen spdlog::spdlog Threads::Threads)

# er_dataset: the host's dataset folder (PNG through OpenCV): layout, writer, checking reader.
if(NOT ER_BOARD_ONLY)
  add_library(er_dataset ${ER_DATASET_SRC})
  target_link_libraries(er_dataset PUBLIC er_common PRIVATE opencv_core opencv_imgcodecs opencv_imgproc)
endif()

# er_raycast: ray casting against a mesh (Embree 3), for the simulated devices and host stages.
if(TARGET embree)
  add_library(er_raycast raycast/ray_caster.cpp)
  target_link_libraries(er_raycast PUBLIC er_common PRIVATE embree)
endif()
