mp_test(train SOURCES losses_test.cpp train_options_test.cpp trainer_test.cpp distributed_test.cpp
  DEPS mp::train mp::bench)
# The shipped configs/ are read by train_options_test.cpp.
target_compile_definitions(train_tests PRIVATE MP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
