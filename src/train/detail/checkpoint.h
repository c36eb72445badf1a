// The files of one module's training: the resumable state (<out>/<module>/last.pt: weights,
// optimizer, completed epochs, best-k list, history), the names of its best-<epoch>.pth
// checkpoints, and its logs (log.jsonl, log.csv), all written via <path>.tmp and renamed. When
// they are written and read: module_checkpoints.h; the loop that fills them is trainer.cpp's.
#pragma once

#include <c10/core/Device.h>

#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "train/detail/torch_fwd.h"
#include "train/trainer.h"

namespace mp::train::detail {

struct TrainState {
  std::string module;       // module_name()
  std::string optimizer;    // "adam" / "adamw"
  std::string fingerprint;  // TrainOptions::module_fingerprint() of the run
  int64_t epochs_done = 0;
  int64_t world_size = 1;  // processes of the run that wrote it (files before it: 1)
  double initial_val_loss = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::pair<int64_t, double>> best;  // (epoch, validation loss), best first
  std::vector<std::string> term_names;
  std::vector<EpochRecord> history;
};

// Writes last.pt atomically: module weights (Module::save), optimizer state, and `state`.
void save_train_state(const std::string& path, const torch::nn::Module& module,
                      const torch::optim::Optimizer& optimizer, const TrainState& state);
// Reads only `state` (kBadInput "<path>: ..." if it is not a training state file).
TrainState read_train_state(const std::string& path);
// Reads `state` and copies the weights into `module` and the moments into `optimizer` (tensors
// placed on `device`); kBadInput if the module's parameters do not match the file's.
TrainState load_train_state(const std::string& path, torch::nn::Module& module,
                            torch::optim::Optimizer& optimizer, const c10::Device& device);

// <dir>/best-<epoch>.pth: the state dict of the epoch's module, with the combined net's keys.
std::string best_path(const std::string& dir, int64_t epoch);

// Removes the best-<epoch>.pth files of `dir` that `state` does not list (left by an epoch
// interrupted after writing its checkpoint but before last.pt), so the folder matches the state.
void remove_stray_best_files(const std::string& dir, const TrainState& state);

// <dir>/log.jsonl and <dir>/log.csv from the whole history (rewritten each epoch, so a resumed
// run's logs equal an uninterrupted run's). Epoch 0 holds the initial validation loss.
void write_logs(const std::string& dir, const TrainState& state);

}  // namespace mp::train::detail
