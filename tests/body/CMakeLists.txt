mp_test(body SOURCES body_model_test.cpp builtin_body_test.cpp forward_kinematics_test.cpp
        DEPS mp::body)
