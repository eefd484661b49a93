# The discrete particle model: dem/ (particles, contacts, neighbour lists, walls, integrator: libmlfb_dem),
# gas/ (volume-averaged gas coupling and the CFD-DEM time loop: libmlfb_dpm_gas), app/ (scene, set-up
# stages, observables, snapshots: libmlfb_dpm and the mlfb-dpm program).
foreach(dir dem gas app)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
