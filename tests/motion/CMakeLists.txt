mp_test(motion SOURCES motions_test.cpp detail/gait_test.cpp DEPS mp::motion Eigen3::Eigen)
