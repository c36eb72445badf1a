mp_test(bench SOURCES report_test.cpp train/bench_train_test.cpp DEPS mp::bench)
