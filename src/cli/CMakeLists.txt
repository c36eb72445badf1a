add_executable(mobileposer
  main.cpp common.cpp summaries.cpp synth.cpp inspect.cpp body.cpp motions.cpp bench.cpp demo.cpp
  import.cpp train.cpp eval.cpp infer.cpp stream.cpp live.cpp replay.cpp export.cpp export_data.cpp view.cpp
  doctor.cpp)
target_link_libraries(mobileposer PRIVATE mp::bench mp::data mp::motion mp::train
                                          mp::eval mp::infer mp::live mp::export mp::view
                                          cxxopts::cxxopts)
target_include_directories(mobileposer PRIVATE ${PROJECT_SOURCE_DIR}/src)
set_target_properties(mobileposer PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
mp_warnings(mobileposer)
