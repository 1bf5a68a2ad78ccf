# Host stages: one library per folder, each run by one etex subcommand (exe/).
foreach(stage receive info eigen)
  file(GLOB SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}/*.cpp)
  add_library(er_host_${stage} ${SRC})
  target_link_libraries(er_host_${stage} PUBLIC er_common er_dataset)
endforeach()
target_link_libraries(er_host_receive PRIVATE er_asio)
target_link_libraries(er_host_eigen PRIVATE PkgConfig::ZSTD)

file(GLOB ETEX_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/exe/*.cpp)
add_executable(etex ${ETEX_SRC})
target_link_libraries(etex PRIVATE er_host_receive er_host_info CLI11::CLI11)
