mp_test(train
  SOURCES losses_test.cpp train_options_test.cpp trainer_test.cpp distributed_test.cpp
          run_setup_test.cpp
  DEPS mp::train mp::bench)
