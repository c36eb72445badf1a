# Losses, the training loop, checkpoints, fine-tuning, the training benchmark (method.md §6).
mp_library(train
  SOURCES losses.cpp train_options.cpp trainer.cpp train_benchmark.cpp detail/module_step.cpp
          detail/checkpoint.cpp
  DEPS mp::models mp::data)
mp_use_torch_pch(mp_train)
