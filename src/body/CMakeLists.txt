mp_library(body SOURCES body_model.cpp builtin_body.cpp builtin_skeleton.cpp forward_kinematics.cpp lbs.cpp
  DEPS mp::io PRIVATE_DEPS Eigen3::Eigen)
