# Losses, the training loop, checkpoints, fine-tuning (docs/method.md §6), and
# data-parallel training on c10d (distributed.cpp).
mp_library(train
  SOURCES losses.cpp train_options.cpp trainer.cpp distributed.cpp
          detail/module_step.cpp detail/checkpoint.cpp detail/run_setup.cpp
          detail/train_context.cpp detail/module_checkpoints.cpp detail/model_assembly.cpp
          detail/preflight.cpp
  DEPS mp::models mp::data)
mp_use_torch_pch(mp_train)
# Debian's LibTorch was built with Gloo: its c10d headers declare ProcessGroupGloo only under
# USE_C10D_GLOO (the symbols are in libtorch_cpu; Gloo's headers come from libgloo-dev). Only
# this file needs them, so it skips the shared precompiled header, built without the macro.
set_source_files_properties(distributed.cpp PROPERTIES
  COMPILE_DEFINITIONS "USE_C10D_GLOO;USE_DISTRIBUTED"
  SKIP_PRECOMPILE_HEADERS ON)
