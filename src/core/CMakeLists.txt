mp_library(core
  SOURCES error.cpp tensor_check.cpp log.cpp detail/terminal.cpp progress.cpp atomic_file.cpp
          config.cpp rotations.cpp runtime.cpp interrupt.cpp benchmark.cpp sha256.cpp
  DEPS mp_torch Threads::Threads ${CMAKE_DL_LIBS}
  PRIVATE_DEPS tomlplusplus::tomlplusplus)
