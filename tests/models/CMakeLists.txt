mp_test(models
  SOURCES rnn_test.cpp state_dict_keys_test.cpp post_process_test.cpp weights_test.cpp
  DEPS mp::models)
