mp_library(core
  SOURCES error.cpp tensor_check.cpp log.cpp detail/terminal.cpp progress.cpp atomic_file.cpp
          config.cpp rotations.cpp runtime.cpp interrupt.cpp benchmark.cpp sha256.cpp json.cpp
          random.cpp world_frame.cpp process.cpp
  DEPS mp_torch Threads::Threads ${CMAKE_DL_LIBS} nlohmann_json::nlohmann_json
  PRIVATE_DEPS tomlplusplus::tomlplusplus)
