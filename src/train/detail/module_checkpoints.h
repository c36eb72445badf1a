// When a module's run reads and writes its checkpoints (docs/method.md §6.7): resuming from
// last.pt on every rank, the best-k selection by validation loss, and the files after each epoch.
// Rank 0 decides and alone writes; the others follow. The files themselves: checkpoint.h.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "train/detail/checkpoint.h"
#include "train/detail/train_context.h"
#include "train/trainer.h"

namespace mp::train::detail {

// With --resume and <dir>/last.pt on rank 0: that state, its weights and optimizer moments in
// every rank's module and optimizer, the folder's stray best files removed, and warnings for
// options or a world size that differ from the interrupted run's. `fresh` carries this run's
// module, optimizer, fingerprint and world size. Otherwise none (the run starts anew).
std::optional<TrainState> resume_module(Context& ctx, ModuleRun& run, const TrainState& fresh);

// Best-k by validation loss (§6.7), decided on rank 0 (which alone writes): the new checkpoint
// is written before last.pt lists it, and an evicted one removed only after (save_epoch), so a
// crash never leaves last.pt naming a missing file.
struct BestUpdate {
  std::vector<std::string> evicted;  // checkpoints that left the best-k list
  bool is_best = false;              // the epoch is the best so far
};
BestUpdate update_best_checkpoints(Context& ctx, ModuleRun& run, TrainState& state,
                                   const EpochRecord& record);

// Logs and last.pt after a completed epoch (rank 0), then the evicted checkpoints go.
void save_epoch(Context& ctx, ModuleRun& run, const TrainState& state,
                const std::vector<std::string>& evicted);

}  // namespace mp::train::detail
