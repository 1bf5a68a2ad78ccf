# Host stages: one library per folder, each run by one etex subcommand (exe/).
foreach(stage receive info eigen reconstruct cells synth align hull report import export)
  file(GLOB SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}/*.cpp)
  add_library(er_host_${stage} ${SRC})
  target_link_libraries(er_host_${stage} PUBLIC er_common er_dataset)
endforeach()
target_link_libraries(er_host_receive PRIVATE er_asio)
target_link_libraries(er_host_eigen PRIVATE PkgConfig::ZSTD)
target_link_libraries(er_host_cells PUBLIC er_host_eigen er_raycast)
target_link_libraries(er_host_synth PUBLIC er_host_cells er_host_eigen er_raycast)
target_link_libraries(er_host_report PUBLIC er_host_synth)
target_link_libraries(er_host_align PUBLIC er_raycast PRIVATE opencv_core opencv_imgproc)
# Calibration: board detection (aruco), calibrateCamera (calib3d), the images it reads.
file(GLOB ER_CALIBRATE_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/calibrate/*.cpp)
add_library(er_host_calibrate ${ER_CALIBRATE_SRC})
target_link_libraries(er_host_calibrate PUBLIC er_common er_dataset opencv_core opencv_imgproc opencv_calib3d opencv_aruco
                      PRIVATE opencv_imgcodecs)
# The scale check reads line-laser profiles as reconstruct does (host/reconstruct/profile_frame.h).
target_link_libraries(er_host_calibrate PRIVATE er_host_reconstruct)
find_package(Open3D REQUIRED)
# Global, so targets outside host/ (tests) that link er_host_reconstruct see it too.
set_target_properties(Open3D::Open3D PROPERTIES IMPORTED_GLOBAL TRUE)
target_link_libraries(er_host_reconstruct PRIVATE Open3D::Open3D)
# omp_set_num_threads for the deterministic mode (host/reconstruct/omp_limit.h): the same libgomp
# Open3D runs its loops on.
find_package(OpenMP REQUIRED)
target_link_libraries(er_host_reconstruct PRIVATE OpenMP::OpenMP_CXX)
target_link_libraries(er_host_hull PRIVATE er_raycast Open3D::Open3D opencv_core opencv_imgproc)
# Exports: the texture is baked through synth, the masks ray-cast, one-channel PNGs by OpenCV.
target_link_libraries(er_host_export PUBLIC er_host_synth er_raycast PRIVATE opencv_core opencv_imgcodecs)
# etex import colmap reads the text model through host/export/colmap_model.h, and JPEG images.
target_link_libraries(er_host_import PRIVATE er_host_export opencv_core opencv_imgcodecs opencv_imgproc)
# Mesh simplification for the appearance model (host/cells/mesh_simplify.cpp).
target_link_libraries(er_host_cells PRIVATE Open3D::Open3D)

file(GLOB ETEX_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/exe/*.cpp)
add_executable(etex ${ETEX_SRC})
target_link_libraries(etex PRIVATE er_host_receive er_host_info CLI11::CLI11)
target_link_libraries(etex PRIVATE er_host_synth er_host_cells)
target_link_libraries(etex PRIVATE er_host_align)
target_link_libraries(etex PRIVATE er_host_hull)
target_link_libraries(etex PRIVATE er_host_import er_host_reconstruct)
target_link_libraries(etex PRIVATE er_host_report)
target_link_libraries(etex PRIVATE er_host_calibrate)
target_link_libraries(etex PRIVATE er_host_export)
