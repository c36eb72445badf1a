// The assembly of <out>/model.pth + model.json after training (docs/method.md §6.7): each
// module's weights from the best checkpoint trained now, else from an earlier run in the same
// folder, else from --init; the sidecar names the source of each, the data and the options.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "body/body_model.h"
#include "data/training_data.h"
#include "io/dataset_file.h"
#include "models/mobileposer_net.h"
#include "train/train_options.h"
#include "train/trainer.h"

namespace mp::train::detail {

// Where one module of model.pth comes from.
struct ModelSource {
  std::string path;  // checkpoint or init file; empty = missing
  bool trained = false;
  int64_t epochs = 0, best_epoch = 0;
  double best_val_loss = std::nan("");
};
using ModelSources = std::array<ModelSource, kNumModules>;

// On rank 0 after training: fills the sources of the modules not trained now from an earlier run
// in options.out, loads every source other than --init (already loaded) into `net`, and writes
// model.pth and model.json into summary.model_path / model_json / model_sources, or, when a
// module has no weights, fills summary.missing_modules and warns instead.
void assemble_model(const TrainOptions& options, models::MobilePoserNetImpl& net,
                    const data::TrainingData& data,
                    const std::vector<io::DatasetAttributes>& attributes,
                    const body::BodyModel& body, ModelSources& sources, int world_size,
                    TrainSummary& summary);

}  // namespace mp::train::detail
