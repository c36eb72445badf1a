# The build's version and commit: regenerated at every build, rewritten only when they change
# (cmake/version.cmake), so a new commit recompiles one small file.
set(MP_VERSION_SOURCE ${PROJECT_BINARY_DIR}/generated/version.cpp)
set(MP_VERSION_COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DVERSION=${PROJECT_VERSION}
    -DOUT=${MP_VERSION_SOURCE} -P ${PROJECT_SOURCE_DIR}/cmake/version.cmake)
execute_process(COMMAND ${MP_VERSION_COMMAND})
add_custom_target(mp_version_source COMMAND ${MP_VERSION_COMMAND} BYPRODUCTS ${MP_VERSION_SOURCE}
                  COMMENT "" VERBATIM)

mp_library(core
  SOURCES error.cpp tensor_check.cpp log.cpp detail/terminal.cpp progress.cpp atomic_file.cpp
          config.cpp rotations.cpp runtime.cpp interrupt.cpp sha256.cpp json.cpp
          random.cpp world_frame.cpp process.cpp resources.cpp ${MP_VERSION_SOURCE}
  DEPS mp_torch Threads::Threads ${CMAKE_DL_LIBS} nlohmann_json::nlohmann_json
  PRIVATE_DEPS tomlplusplus::tomlplusplus)
add_dependencies(mp_core mp_version_source)
# Development fallback of the resource lookup (core/resources.h): only this file knows the trees.
set_source_files_properties(resources.cpp PROPERTIES COMPILE_DEFINITIONS
  "MP_SOURCE_TREE=\"${PROJECT_SOURCE_DIR}\";MP_BUILD_TREE=\"${PROJECT_BINARY_DIR}\"")
