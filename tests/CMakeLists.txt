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
  gtest_discover_tests(test_${area} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${area})
endfunction()

er_test_area(common er_common)
er_test_area(hal er_hal er_hal_sim)
er_test_area(firmware er_firmware er_hal_sim er_asio)
if(NOT ER_BOARD_ONLY)
  er_test_area(dataset er_dataset)
  er_test_area(host er_host_receive er_host_info er_dataset er_asio)
  er_test_area(integration er_firmware er_host_receive er_host_info er_dataset er_hal_sim er_asio)
endif()
