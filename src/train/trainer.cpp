// The training loop (docs/method.md §6.5–6.7, D13–D16): train(), each module's epochs with their
// steps, validation and logging. What it leans on, in detail/: the preflight (preflight.cpp), the
// seeds and device (run_setup.cpp), resume and best-k checkpoints (module_checkpoints.cpp) and the
// assembly of model.pth + model.json (model_assembly.cpp).
#include "train/trainer.h"

#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <memory>
#include <optional>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "core/log.h"
#include "core/progress.h"
#include "core/runtime.h"
#include "train/detail/checkpoint.h"
#include "train/detail/model_assembly.h"
#include "train/detail/module_checkpoints.h"
#include "train/detail/module_step.h"
#include "train/detail/preflight.h"
#include "train/detail/run_setup.h"
#include "train/detail/train_context.h"
#include "train/distributed.h"

namespace mp::train {
namespace {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using detail::Context;
using detail::epoch_seed;
using detail::ModuleRun;
using detail::rank_seed;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

std::string format_loss(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.5g", value);
  return buffer;
}

std::string samples_rate(double per_s) {
  char buffer[48];
  std::snprintf(buffer, sizeof buffer, "%.1f samples/s", per_s);
  return buffer;
}

struct EpochLoss {
  double total = 0;
  std::vector<double> terms;
  std::vector<std::string> names;
  int64_t samples = 0;
  void add(const LossTerms& loss, double total_value, int64_t batch) {
    if (names.empty()) {
      for (const auto& [name, t] : loss.terms) names.push_back(name);
      terms.assign(names.size(), 0.0);
    }
    total += total_value * static_cast<double>(batch);
    for (size_t k = 0; k < loss.terms.size(); ++k) {
      terms[k] += loss.terms[k].second.item<double>() * static_cast<double>(batch);
    }
    samples += batch;
  }
  void add_sums(const EpochLoss& other) {
    if (names.empty()) names = other.names;
    if (terms.empty()) terms.assign(other.terms.size(), 0.0);
    total += other.total;
    for (size_t k = 0; k < terms.size() && k < other.terms.size(); ++k) terms[k] += other.terms[k];
    samples += other.samples;
  }
  // Sums over the ranks (total and terms weighted by samples, as add() keeps them); `term_count`
  // sizes a rank that saw no batch.
  void all_reduce(ProcessGroup& group, size_t term_count, const std::string& what) {
    if (terms.empty()) terms.assign(term_count, 0.0);
    MP_CHECK(terms.size() == term_count, "loss term count");
    std::vector<at::Tensor> sums{
        torch::empty({static_cast<int64_t>(term_count) + 2}, torch::kDouble)};
    auto a = sums[0].accessor<double, 1>();
    a[0] = static_cast<double>(samples);
    a[1] = total;
    for (size_t k = 0; k < term_count; ++k) a[static_cast<int64_t>(k) + 2] = terms[k];
    group.all_reduce_sum(sums, what);
    samples = static_cast<int64_t>(std::llround(a[0]));
    total = a[1];
    for (size_t k = 0; k < term_count; ++k) terms[k] = a[static_cast<int64_t>(k) + 2];
  }
  double mean() const { return samples > 0 ? total / static_cast<double>(samples) : std::nan(""); }
  std::vector<double> term_means() const {
    std::vector<double> out;
    for (double t : terms)
      out.push_back(samples > 0 ? t / static_cast<double>(samples) : std::nan(""));
    return out;
  }
};

// Loss terms of a module's loss (losses.h), known before any batch ran.
size_t term_count(const Context& ctx, ModuleKind m) {
  switch (m) {
    case ModuleKind::kPoser:
      return 3;
    case ModuleKind::kJoints:
      return 2;
    case ModuleKind::kFootContact:
      return 1;
    case ModuleKind::kVelocity:
      return ctx.options->compat ? 3 : ctx.options->velocity_loss.windows.size();
  }
  return 0;
}

// This rank's share of each batch of the epoch (rank_slice()); one process: the batches.
struct RankBatches {
  std::vector<std::vector<data::WindowItem>> local;  // the non-empty slices, in order
  std::vector<int64_t> local_sizes, global_sizes;    // per step
};
RankBatches rank_batches(const Context& ctx, const std::vector<data::WindowItem>& items,
                         int64_t batch_size, bool shuffle, bool drop_last, uint64_t seed) {
  RankBatches out;
  for (auto& global :
       data::batch_groups(items, batch_size * ctx.world(), shuffle, drop_last, seed)) {
    out.global_sizes.push_back(static_cast<int64_t>(global.size()));
    auto slice = ctx.group ? rank_slice(global, ctx.rank(), ctx.world()) : std::move(global);
    out.local_sizes.push_back(static_cast<int64_t>(slice.size()));
    if (!slice.empty()) out.local.push_back(std::move(slice));
  }
  return out;
}

// Validation (or initial) loss in eval mode: no dropout, no gradient. Noise, shuffling and
// drop-last only under compat (D16).
EpochLoss evaluate(Context& ctx, const detail::StepSettings& settings, int64_t batch_size,
                   uint64_t seed) {
  const bool compat = ctx.options->compat;
  const auto& items = *ctx.val_items;
  const bool drop_last = compat && static_cast<int64_t>(items.size()) >= batch_size * ctx.world();
  auto& module = detail::module_of(*ctx.net, settings.module);
  module.eval();
  torch::NoGradGuard no_grad;
  auto batches = rank_batches(ctx, items, batch_size, /*shuffle=*/compat, drop_last, seed);
  data::BatchLoader loader(*ctx.data, std::move(batches.local));
  EpochLoss loss;
  while (auto batch = loader.next()) {
    core::throw_if_interrupted();
    const auto b = detail::batch_to_device(*batch, ctx.device);
    const auto terms = detail::module_loss(*ctx.net, settings, b, /*add_noise=*/compat);
    loss.add(terms, terms.total.item<double>(), batch->size());
  }
  if (ctx.group) {
    loss.all_reduce(*ctx.group, term_count(ctx, settings.module), "the validation loss reduction");
  }
  return loss;
}

detail::StepSettings step_settings(const Context& ctx, ModuleKind m) {
  detail::StepSettings s;
  s.module = m;
  s.rest_joints = ctx.rest_joints;
  s.noise_std = ctx.options->module(m).noise_std;
  s.compat = ctx.options->compat;
  s.velocity_loss = ctx.options->velocity_loss;
  return s;
}

ModuleSummary summary_from_state(ModuleKind m, const detail::TrainState& state,
                                 const std::string& dir) {
  ModuleSummary s;
  s.module = m;
  s.epochs = state.epochs_done;
  s.initial_val_loss = state.initial_val_loss;
  s.term_names = state.term_names;
  s.history = state.history;
  if (!state.best.empty()) {
    s.best_epoch = state.best.front().first;
    s.best_val_loss = state.best.front().second;
    s.best_checkpoint = detail::best_path(dir, s.best_epoch);
  }
  return s;
}

ModuleRun begin_module(Context& ctx, ModuleKind m) {
  const auto& options = *ctx.options;
  const auto& mo = options.module(m);
  const std::string name = module_name(m);
  const std::string dir = options.out + "/" + name;
  auto settings = step_settings(ctx, m);
  auto& module = detail::module_of(*ctx.net, m);
  auto optimizer = detail::make_optimizer(module, mo);
  const bool compat = options.compat;
  // Differs from the original (§6.5): gradient clipping on by default; compat turns it off.
  return ModuleRun{m,
                   mo,
                   name,
                   dir,
                   dir + "/last.pt",
                   std::move(settings),
                   module,
                   std::move(optimizer),
                   compat || options.drop_last,
                   compat ? 0.0 : mo.grad_clip_norm,
                   nullptr,
                   0};
}

// The state of an interrupted run from last.pt (--resume), or a new one holding the initial
// validation loss.
detail::TrainState resume_or_start(Context& ctx, ModuleRun& run) {
  const auto& options = *ctx.options;
  const int world = ctx.world();
  detail::TrainState state;
  state.module = run.name;
  state.optimizer = optimizer_name(run.mo.optimizer);
  state.fingerprint = options.module_fingerprint(run.m);
  state.world_size = world;
  if (auto resumed = detail::resume_module(ctx, run, state)) return *resumed;
  if (ctx.writer()) core::create_directories(run.dir);
  const int m = static_cast<int>(run.m);
  torch::manual_seed(rank_seed(epoch_seed(options.seed, m, 0), ctx.rank()));
  const auto initial =
      evaluate(ctx, run.settings, run.mo.batch_size, epoch_seed(options.seed, m, 0));
  state.initial_val_loss = initial.mean();
  state.term_names = initial.names;
  core::log_info(run.name + ": initial validation loss " + format_loss(state.initial_val_loss));
  return state;
}

// Forward and backward of this rank's slice of one step (none when the slice is empty), the
// gradients summed over the ranks; returns the step's loss over all ranks.
EpochLoss forward_backward(Context& ctx, ModuleRun& run, const std::optional<data::Batch>& batch,
                           int64_t local_size, int64_t global_size) {
  run.optimizer->zero_grad();
  if (run.reducer) run.reducer->begin_step();
  EpochLoss step_loss;
  if (batch) {
    const auto b = detail::batch_to_device(*batch, ctx.device);
    const auto loss = detail::module_loss(*ctx.net, run.settings, b, /*add_noise=*/true);
    const double value = loss.total.item<double>();
    step_loss.add(loss, value, batch->size());
    if (!run.reducer) {
      if (std::isfinite(value)) loss.total.backward();
    } else {
      // Every rank runs backward (a non-finite loss included) so all issue the same
      // all-reduces; the gradients summed over ranks are then the window-weighted mean.
      (loss.total * (static_cast<double>(local_size) / static_cast<double>(global_size)))
          .backward();
    }
  }
  if (run.reducer) {
    run.reducer->finish_step();
    step_loss.all_reduce(*ctx.group, run.terms_per_step, "the step loss reduction");
  }
  return step_loss;
}

// kBadInput naming the epoch, the step and what to do when the loss or the gradient norm is not
// finite: the step is not taken, so last.pt keeps the last good epoch.
void stop_if_not_finite(const ModuleRun& run, const detail::TrainState& state, double loss,
                        double grad_norm, int64_t epoch, int64_t step, int64_t steps) {
  if (std::isfinite(loss) && std::isfinite(grad_norm)) return;
  const std::string what = std::isfinite(loss) ? "gradient norm is " + format_loss(grad_norm)
                                               : "loss is " + format_loss(loss);
  const std::string kept =
      state.epochs_done > 0
          ? "the last good checkpoint " + run.last + " (epoch " +
                std::to_string(state.epochs_done) + ") is kept; lower train." + run.name +
                ".lr and continue with --resume"
          : "no epoch was completed, so there is no checkpoint; lower train." + run.name + ".lr";
  throw Error::bad_input("train: " + run.name + ": " + what + " at epoch " + std::to_string(epoch) +
                         ", step " + std::to_string(step) + " of " + std::to_string(steps) +
                         "; training stopped: " + kept);
}

// One pass over the training windows with `seed` (shuffle, dropout, noise); returns the
// epoch's training loss.
EpochLoss train_epoch(Context& ctx, ModuleRun& run, const detail::TrainState& state, int64_t epoch,
                      uint64_t seed) {
  torch::manual_seed(rank_seed(seed, ctx.rank()));
  run.module.train();
  // Same seed on every rank: one shuffle, each rank its slice of every batch (rank_slice()).
  auto batches = rank_batches(ctx, ctx.data->train_items(), run.mo.batch_size, /*shuffle=*/true,
                              run.drop_last, seed);
  const auto steps = static_cast<int64_t>(batches.global_sizes.size());
  data::BatchLoader loader(*ctx.data, std::move(batches.local));
  const std::string epoch_label = std::to_string(epoch) + "/" + std::to_string(run.mo.epochs);
  EpochLoss train_loss;
  core::Progress progress(run.name + " epoch " + epoch_label, steps, "steps");
  for (int64_t step = 1; step <= steps; ++step) {
    const int64_t local_size = batches.local_sizes[static_cast<size_t>(step - 1)];
    const int64_t global_size = batches.global_sizes[static_cast<size_t>(step - 1)];
    std::optional<data::Batch> batch;
    if (local_size > 0) batch = loader.next();
    const EpochLoss step_loss = forward_backward(ctx, run, batch, local_size, global_size);
    const double value = step_loss.mean();
    double grad_norm = 0;
    if (std::isfinite(value) && run.clip > 0) {
      grad_norm = torch::nn::utils::clip_grad_norm_(run.module.parameters(), run.clip);
    }
    stop_if_not_finite(run, state, value, grad_norm, epoch, step, steps);
    run.optimizer->step();
    train_loss.add_sums(step_loss);
    const double elapsed = progress.elapsed_s();
    char note[96];
    std::snprintf(note, sizeof note, "%.1f samples/s, loss %.5g",
                  elapsed > 0 ? static_cast<double>(train_loss.samples) / elapsed : 0.0,
                  train_loss.mean());
    progress.set_note(note);
    progress.advance();
  }
  progress.finish();
  return train_loss;
}

ModuleSummary train_module(Context& ctx, ModuleKind m) {
  const auto start = Clock::now();
  ModuleRun run = begin_module(ctx, m);
  detail::TrainState state = resume_or_start(ctx, run);

  ModuleSummary summary = summary_from_state(m, state, run.dir);
  summary.train_windows = static_cast<int64_t>(ctx.data->train_items().size());
  summary.val_windows = static_cast<int64_t>(ctx.val_items->size());
  if (state.epochs_done >= run.mo.epochs) {
    core::log_info(run.name + ": already trained for " + std::to_string(state.epochs_done) +
                   " epochs");
    summary.seconds = seconds_since(start);
    return summary;
  }

  if (ctx.group) {
    run.reducer =
        std::make_unique<GradientReducer>(*ctx.group, run.module.parameters(), ctx.bucket_mb);
  }
  run.terms_per_step = term_count(ctx, m);

  double train_seconds_total = 0;
  int64_t samples_total = 0;
  for (int64_t epoch = state.epochs_done + 1; epoch <= run.mo.epochs; ++epoch) {
    const auto epoch_start = Clock::now();
    const uint64_t seed = epoch_seed(ctx.options->seed, static_cast<int>(m), epoch);
    const EpochLoss train_loss = train_epoch(ctx, run, state, epoch, seed);
    const double train_seconds = seconds_since(epoch_start);
    train_seconds_total += train_seconds;
    samples_total += train_loss.samples;
    const auto val = evaluate(ctx, run.settings, run.mo.batch_size, seed ^ 1);

    EpochRecord record;
    record.epoch = epoch;
    record.train_loss = train_loss.mean();
    record.train_terms = train_loss.term_means();
    record.val_loss = val.mean();
    record.val_terms = val.term_means();
    record.seconds = seconds_since(epoch_start);
    record.samples_per_s =
        train_seconds > 0 ? static_cast<double>(train_loss.samples) / train_seconds : 0;
    state.history.push_back(record);

    const auto best = detail::update_best_checkpoints(ctx, run, state, record);
    state.epochs_done = epoch;
    detail::save_epoch(ctx, run, state, best.evicted);
    core::log_info(run.name + " epoch " + std::to_string(epoch) + "/" +
                   std::to_string(run.mo.epochs) + ": train " + format_loss(record.train_loss) +
                   ", val " + format_loss(record.val_loss) + (best.is_best ? " (best)" : "") +
                   ", " + core::format_duration(record.seconds) + ", " +
                   samples_rate(record.samples_per_s));
  }

  ModuleSummary out = summary_from_state(m, state, run.dir);
  out.train_windows = summary.train_windows;
  out.val_windows = summary.val_windows;
  out.epochs_run = run.mo.epochs - summary.epochs;
  out.seconds = seconds_since(start);
  out.samples_per_s =
      train_seconds_total > 0 ? static_cast<double>(samples_total) / train_seconds_total : 0;
  return out;
}

}  // namespace

TrainSummary train(const TrainOptions& options_in) {
  const auto start = Clock::now();
  TrainOptions options = options_in;
  options.validate();
  core::keep_freed_memory();
  const core::TrainingThreads training_threads;
  // Only the Velocity module needs translation targets (§4.5); compat splits by window (D15).
  options.data_options.with_velocity = options.trains(ModuleKind::kVelocity);
  if (options.compat) options.data_options.by_sequence = false;

  Context ctx;
  ctx.options = &options;
  ctx.bucket_mb = options.distributed.bucket_mb;
  std::unique_ptr<ProcessGroup> group;
  if (options.distributed.worker && options.distributed.world_size > 1) {
    if (options.distributed.rank > 0) {
      // Rank 0 alone reports; the others still print their errors (cli/main.cpp).
      core::set_log_level(core::LogLevel::kQuiet);
      core::set_progress_mode(core::ProgressMode::kNever);
    }
    group = std::make_unique<ProcessGroup>(options.distributed);
    ctx.group = group.get();
  }

  // Preflight: every input is read and checked before anything is written; with several ranks
  // all stop when one finds bad input.
  detail::Prepared prepared;
  std::exception_ptr failure;
  try {
    prepared = detail::prepare(options, ctx);
  } catch (...) {
    failure = std::current_exception();
  }
  if (ctx.group) {
    ctx.group->agree(failure, "its input checks");
  } else if (failure) {
    std::rethrow_exception(failure);
  }
  const auto& data = *prepared.data;
  const auto& body_model = prepared.body_model;
  const auto& attributes = prepared.attributes;
  auto& sources = prepared.sources;
  // One set of weights: rank 0's (random with the same seed everywhere, or its --init).
  detail::broadcast_weights(ctx, *ctx.net, "broadcasting the initial weights");

  if (options.overwrite && ctx.writer()) {
    for (const auto m : options.modules) {
      std::error_code ec;
      fs::remove_all(options.out + "/" + module_name(m), ec);
    }
  }

  if (ctx.writer()) core::create_directories(options.out);
  TrainSummary summary;
  summary.world_size = ctx.world();
  summary.rank = ctx.rank();
  summary.out = options.out;
  summary.device = ctx.device.str();
  summary.sequences = data.num_sequences();
  summary.frames = data.num_frames();
  summary.train_windows = static_cast<int64_t>(data.train_items().size());
  summary.val_windows = static_cast<int64_t>(data.val_items().size());
  core::log_info("train: " + std::to_string(summary.sequences) + " sequences, " +
                 std::to_string(summary.frames) + " frames, " +
                 std::to_string(summary.train_windows) + " training / " +
                 std::to_string(summary.val_windows) + " validation windows, " +
                 std::to_string(data.combos().size()) + " combos, device " + summary.device);

  for (const auto m : options.modules) {
    summary.modules.push_back(train_module(ctx, m));
    const auto& s = summary.modules.back();
    auto& source = sources[static_cast<int>(m)];
    source = {s.best_checkpoint, true, s.epochs, s.best_epoch, s.best_val_loss};
  }

  if (!ctx.writer()) {
    ctx.group->barrier("waiting for rank 0 to write the model");
    summary.seconds = seconds_since(start);
    return summary;
  }
  // Assembly (§6.7): the best checkpoint of each module trained now; otherwise one from an
  // earlier run in the same folder; otherwise the --init weights.
  detail::assemble_model(options, *ctx.net, data, attributes, *body_model, sources, ctx.world(),
                         summary);
  if (ctx.group) ctx.group->barrier("waiting for rank 0 to write the model");
  summary.seconds = seconds_since(start);
  return summary;
}

}  // namespace mp::train