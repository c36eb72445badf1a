# The installed, relocated prefix on its own (docs/install.md): `cmake --install` of this build,
# moved elsewhere, used with the source and build trees hidden; examples/embed built against it.
mp_test(install SOURCES install_test.cpp DEPS mp::io)
target_compile_definitions(install_tests PRIVATE MP_BUILD_DIR="${PROJECT_BINARY_DIR}"
                           MP_CMAKE_COMMAND="${CMAKE_COMMAND}" MP_CXX_COMPILER="${CMAKE_CXX_COMPILER}")
add_dependencies(install_tests mobileposer mp_api)
set_tests_properties(install PROPERTIES TIMEOUT 900)
