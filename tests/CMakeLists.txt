# One GoogleTest executable per module, mirroring lib/, server/ and client/.
foreach(module common radar sim model train place baseline sequence eval server client cli shipped fuzz)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
