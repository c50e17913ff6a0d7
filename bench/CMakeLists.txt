# Benchmarks: one folder per module; each prints its comparisons side by side as ratios.
foreach(module radar sim model train place baseline sequence eval server client)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
