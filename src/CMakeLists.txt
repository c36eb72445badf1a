# Libraries in dependency order (DESIGN.md "Layout").
foreach(lib core io body data models train physics infer eval export live view cli)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${lib}/CMakeLists.txt AND NOT lib IN_LIST MP_SKIP_LIBS)
    add_subdirectory(${lib})
  endif()
endforeach()
