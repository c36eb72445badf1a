# Offline and streaming inference, translation fusion, physics hook, output formats, the infer /
# stream jobs (docs/method.md §5.5–§9, §11).
mp_library(infer
  SOURCES model.cpp translation.cpp offline.cpp streaming.cpp detail/lstm_kernel.cpp
          detail/network_kernel.cpp detail/task_pool.cpp
          detail/frame_math.cpp output_formats.cpp imu_csv.cpp inputs.cpp
          physics_hook.cpp infer_job.cpp stream_replay.cpp
  DEPS mp::models mp::physics mp::data mp_torch)
mp_use_torch_pch(mp_infer)
