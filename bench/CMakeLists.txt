# Benchmarks: built with the project, run outside the test suite (bench/run-all).
foreach(dir flow closures piv coupler dpm)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
