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
  target_link_libraries(er_hal_sim PRIVATE embree)
  target_compile_definitions(er_hal_sim PRIVATE ER_HAVE_EMBREE=1)
endif()

add_library(er_hal rig_devices.cpp)
target_link_libraries(er_hal PUBLIC er_common er_hal_drivers PRIVATE er_hal_sim)
