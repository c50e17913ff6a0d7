# Each module is its own static library; see docs/architecture.md for who may depend on whom.
foreach(module common radar sim model train place baseline sequence eval)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
