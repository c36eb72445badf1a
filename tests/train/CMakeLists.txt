mp_test(train SOURCES losses_test.cpp DEPS mp::train)
