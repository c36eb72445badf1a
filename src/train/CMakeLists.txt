# Losses, the training loop, checkpoints, fine-tuning (method.md §6).
mp_library(train SOURCES losses.cpp DEPS mp::models)
mp_use_torch_pch(mp_train)
