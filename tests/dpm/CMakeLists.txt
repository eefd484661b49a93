# DPM tests by part: dem/ (contacts, neighbour lists, integrator), gas/ (coupling), app/ (program, observables).
foreach(dir dem gas app)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
