# The generated motion library (the `motions` command): procedural clips written as AMASS files,
# with the gait planner, keyframed clips and the translation solver in detail/.
mp_library(motion
  SOURCES motions.cpp detail/gait.cpp detail/keyframed_clips.cpp detail/motion_pose.cpp
          detail/translation_solver.cpp
  DEPS mp::data PRIVATE_DEPS Eigen3::Eigen)
