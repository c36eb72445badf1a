// Resume, best-k and per-epoch saving of a module's run (see module_checkpoints.h).
#include "train/detail/module_checkpoints.h"

#include <torch/torch.h>

#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>

#include "core/config.h"
#include "core/log.h"
#include "models/weights.h"

namespace mp::train::detail {
namespace {
namespace fs = std::filesystem;

// "key = value" of each option in fingerprint `now` that `before` lacks or holds with another
// value. Matched by the key's last part: fingerprints of older versions put the shared keys
// (seed, data...) under [train.<module>], and all last parts of a fingerprint are distinct.
std::string changed_options(const std::string& before, const std::string& now) {
  const auto last_part = [](const std::string& key) { return key.substr(key.rfind('.') + 1); };
  const auto old_config = core::Config::parse(before, "last.pt fingerprint");
  const auto new_config = core::Config::parse(now, "fingerprint");
  std::map<std::string, std::string> old_values;
  for (const auto& [key, value] : old_config.entries())
    old_values[last_part(key)] = old_config.value_toml(key);
  std::string out;
  for (const auto& [key, value] : new_config.entries()) {
    const auto it = old_values.find(last_part(key));
    const std::string text = new_config.value_toml(key);
    if (it == old_values.end() || it->second != text)
      out += (out.empty() ? "" : ", ") + key + " = " + text;
  }
  return out;
}

// Rank 0's last.pt into every rank's module and optimizer (other machines need not see <out>).
TrainState load_state_everywhere(Context& ctx, const std::string& last, torch::nn::Module& module,
                                 torch::optim::Optimizer& optimizer) {
  if (!ctx.group) return load_train_state(last, module, optimizer, ctx.device);
  std::string bytes;
  if (ctx.writer()) {
    std::ifstream in(last, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  bytes = ctx.group->broadcast_bytes(bytes, 0, "sending " + last + " to the ranks");
  if (ctx.writer()) return load_train_state(last, module, optimizer, ctx.device);
  const auto copy =
      (fs::temp_directory_path() / ("mobileposer-resume-" + std::to_string(::getpid()) + "-rank" +
                                    std::to_string(ctx.rank()) + ".pt"))
          .string();
  {
    std::ofstream out(copy, std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }
  try {
    auto state = load_train_state(copy, module, optimizer, ctx.device);
    std::error_code ec;
    fs::remove(copy, ec);
    return state;
  } catch (...) {
    std::error_code ec;
    fs::remove(copy, ec);
    throw;
  }
}

}  // namespace

std::optional<TrainState> resume_module(Context& ctx, ModuleRun& run, const TrainState& fresh) {
  const int world = ctx.world();
  if (!rank0_decides(ctx, ctx.options->resume && ctx.writer() && fs::exists(run.last),
                     "deciding whether to resume " + run.name)) {
    return std::nullopt;
  }
  TrainState state = load_state_everywhere(ctx, run.last, run.module, *run.optimizer);
  const std::string changed = changed_options(state.fingerprint, fresh.fingerprint);
  if (!changed.empty()) {
    core::log_warning(run.name +
                      ": resuming with options that differ from the interrupted run: " + changed);
  }
  if (state.world_size != world) {
    core::log_warning(run.name + ": " + run.last + " was written by a run of " +
                      std::to_string(state.world_size) + " process(es); resuming with " +
                      std::to_string(world) + ", so a step now averages " + std::to_string(world) +
                      " × " + std::to_string(run.mo.batch_size) + " windows");
  }
  state.fingerprint = fresh.fingerprint;
  state.world_size = world;
  if (ctx.writer()) remove_stray_best_files(run.dir, state);
  broadcast_weights(ctx, run.module, "broadcasting the resumed " + run.name + " weights");
  core::log_info(run.name + ": resuming after epoch " + std::to_string(state.epochs_done) +
                 " from " + run.last);
  return state;
}

BestUpdate update_best_checkpoints(Context& ctx, ModuleRun& run, TrainState& state,
                                   const EpochRecord& record) {
  BestUpdate out;
  const bool selected =
      rank0_decides(ctx,
                    std::isfinite(record.val_loss) &&
                        (static_cast<int64_t>(state.best.size()) < run.mo.keep_best ||
                         record.val_loss < state.best.back().second),
                    "the best-k decision");
  if (!selected) return out;
  if (ctx.writer()) {
    models::save_weights(run.module, best_path(run.dir, record.epoch), module_prefix(run.m));
  }
  out.is_best = state.best.empty() || record.val_loss < state.best.front().second;
  state.best.emplace_back(record.epoch, record.val_loss);
  std::stable_sort(state.best.begin(), state.best.end(),
                   [](const auto& a, const auto& b) { return a.second < b.second; });
  while (static_cast<int64_t>(state.best.size()) > run.mo.keep_best) {
    out.evicted.push_back(best_path(run.dir, state.best.back().first));
    state.best.pop_back();
  }
  return out;
}

void save_epoch(Context& ctx, ModuleRun& run, const TrainState& state,
                const std::vector<std::string>& evicted) {
  if (!ctx.writer()) return;
  write_logs(run.dir, state);
  save_train_state(run.last, run.module, *run.optimizer, state);
  for (const auto& path : evicted) {
    std::error_code ec;
    fs::remove(path, ec);
  }
}

}  // namespace mp::train::detail
