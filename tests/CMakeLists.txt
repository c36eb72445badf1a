# One GoogleTest executable per library, plus end-to-end tests of the CLI.

# Fixtures shared by several of them (tests/support/*.h, header-only; each test links the libraries
# the headers it includes need).
add_library(mp_test_support INTERFACE)
target_include_directories(mp_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mp_test_support INTERFACE GTest::gtest)

foreach(lib core io body data motion models train physics infer eval export live view api bench e2e
            install)
  add_subdirectory(${lib})
endforeach()
