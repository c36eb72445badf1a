# Physics-aware refinement: character model, rigid-body dynamics, QP solver, per-frame optimizer
# (docs/physics.md). Eigen only; no LibTorch headers in this library (the built-in body's joints come
# through body/builtin_skeleton.h, which has none).
mp_library(physics
  SOURCES character_model.cpp dynamics.cpp euler.cpp qp_solver.cpp optimizer_options.cpp
          optimizer.cpp frame_qp.cpp sequence.cpp effect_check.cpp synthetic_motion.cpp
  DEPS mp::body Eigen3::Eigen)
