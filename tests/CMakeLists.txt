# One GoogleTest executable per library, plus end-to-end tests of the CLI.
foreach(lib core io body data models train physics infer eval export live view e2e)
  add_subdirectory(${lib})
endforeach()
