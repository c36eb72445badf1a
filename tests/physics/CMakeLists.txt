mp_test(physics
  SOURCES character_model_test.cpp dynamics_test.cpp euler_test.cpp qp_solver_test.cpp
          optimizer_options_test.cpp optimizer_test.cpp effect_check_test.cpp
          synthetic_motion_test.cpp
  DEPS mp::physics)
