# Physics-aware refinement: character model, rigid-body dynamics, QP solver, per-frame optimizer
# (physics.md). Eigen only; no LibTorch headers in this library.
mp_library(physics
  SOURCES character_model.cpp dynamics.cpp euler.cpp qp_solver.cpp optimizer.cpp effect_check.cpp
          synthetic_motion.cpp benchmark.cpp
  DEPS mp::core Eigen3::Eigen)
