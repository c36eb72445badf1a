mp_test(eval SOURCES metrics_test.cpp evaluate_test.cpp report_test.cpp plots_test.cpp DEPS mp::eval)
