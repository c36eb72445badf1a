# Libraries in dependency order (docs/architecture.md "Layout").
foreach(lib core io body data motion models train physics infer eval export live view api cli)
  add_subdirectory(${lib})
endforeach()
