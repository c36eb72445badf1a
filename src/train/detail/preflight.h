// The preflight of train() (docs/method.md §6.5–6.7): every input (data, body model, --init, an
// earlier run in --out) is read and checked before anything is written, the device chosen and
// the combined net built with its initial weights. The loop that follows: trainer.cpp.
#pragma once

#include <memory>
#include <vector>

#include "body/body_model.h"
#include "data/training_data.h"
#include "io/dataset_file.h"
#include "train/detail/model_assembly.h"
#include "train/detail/train_context.h"
#include "train/train_options.h"

namespace mp::train::detail {

// What the preflight reads, before anything is written.
struct Prepared {
  std::shared_ptr<const body::BodyModel> body_model;
  std::vector<io::DatasetAttributes> attributes;
  std::unique_ptr<data::TrainingData> data;
  ModelSources sources;  // the modules --init provides
};

// Reads and checks every input and fills ctx's device, data, validation items, rest joints and
// net (seeded, --init loaded, on the device); on rank 0 also checks the run folder: an existing
// last.pt needs --resume or --overwrite, and a resumed one must hold the same module and
// optimizer (the other ranks never touch the folder). Expands options.data's globs.
Prepared prepare(TrainOptions& options, Context& ctx);

}  // namespace mp::train::detail
