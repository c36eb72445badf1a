// Options of the training stage (docs/method.md §6.5–6.7, §12 D13–D16): the modules to train, their
// hyperparameters, the dataset options, device, seed and compat, read from the TOML sections
// [train], [train.<module>] and [data]. The loop itself is trainer.h's.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "data/training_data.h"
#include "train/distributed.h"
#include "train/losses.h"

namespace mp::core {
class Config;
}

namespace mp::train {

// The four networks, trained separately with GT joints as input (docs/method.md §6.6).
enum class ModuleKind { kPoser = 0, kJoints = 1, kFootContact = 2, kVelocity = 3 };
constexpr int kNumModules = 4;

// Poser, Joints, FootContact, Velocity: the method's training order (§6.6).
const std::array<ModuleKind, kNumModules>& training_order();
// "poser", "joints", "foot_contact", "velocity" (config sections, folder names, --module).
const char* module_name(ModuleKind module);
// Key prefix in the combined state dict (docs/method.md §5.4): "pose.", "joints.", "foot_contact.",
// "velocity.".
const char* module_prefix(ModuleKind module);
// kBadInput "<where>: unknown module '<name>'; expected one of ..." for other names.
ModuleKind parse_module(const std::string& name, const std::string& where = "--module");
// Names (or "all") -> modules in training order, without repeats.
std::vector<ModuleKind> parse_modules(const std::vector<std::string>& names,
                                      const std::string& where = "--module");

enum class OptimizerKind { kAdam, kAdamW };
// "adam" / "adamw": the config value, and the kind a last.pt records.
const char* optimizer_name(OptimizerKind kind);

struct ModuleTrainOptions {
  int64_t epochs = 60;       // passes over the training windows; >= 1 (§6.5; the paper: 80, §13)
  int64_t batch_size = 256;  // windows per step; >= 1 (§6.5: 256, fine-tuning 32)
  double lr = 1e-3;          // step size; > 0 (§6.5: 1e-3, fine-tuning 5e-5); no schedule
  OptimizerKind optimizer = OptimizerKind::kAdam;  // Joints: AdamW (§6.1), others Adam
  double weight_decay = 0;  // Adam: L2 added to the gradient; AdamW: decoupled; >= 0
  // Max global L2 norm of the gradient, 0 = off. 1.0 as the paper reportedly
  // says; the original code does not clip (§6.5), so compat forces 0.
  double grad_clip_norm = 1.0;
  int64_t keep_best = 3;  // best-k checkpoints kept by validation loss; >= 1 (§6.7)
  // Std of the Gaussian noise added to the GT joint inputs, m, drawn fresh every step (§6.2–6.4:
  // 0.04 Poser and FootContact, 0.025 Velocity; Joints has no joint input, so 0); >= 0.
  double noise_std = 0;

  // kBadInput "<section>.<key> = <value>: <rule>".
  void validate(const std::string& section) const;
};

// The method's values for one module (§6.1–6.5).
ModuleTrainOptions default_module_options(ModuleKind module);

struct TrainOptions {
  std::vector<std::string> data;  // dataset files (.h5), read together
  std::string out;                // run folder: <out>/<module>/..., <out>/model.pth
  // Weights to start from (fine-tuning, §6.6): a combined model.pth or a module checkpoint.
  // Modules not trained here keep these weights in the assembled model.
  std::string init;
  std::vector<ModuleKind> modules = {training_order().begin(), training_order().end()};
  std::array<ModuleTrainOptions, kNumModules> module_options = {
      default_module_options(ModuleKind::kPoser), default_module_options(ModuleKind::kJoints),
      default_module_options(ModuleKind::kFootContact),
      default_module_options(ModuleKind::kVelocity)};
  // Windows, combos, split (§4). with_velocity is set by the trainer: only the Velocity module
  // needs translation targets, so Joints/Poser fine-tuning works on data without translation.
  data::TrainingDataOptions data_options;
  VelocityLossOptions velocity_loss;  // form and windows (D14); compat uses the original's
  std::string body_model;  // SMPL-layout .npz for the FK loss's rest joints; "" = built-in body
  std::string device = "auto";  // "auto" (cuda when the LibTorch build has it), "cpu", "cuda[:N]"
  uint64_t seed = 42;           // weights, shuffling, dropout and noise, per (module, epoch)
  // Dropout after the ReLU of every block while training (docs/method.md §5.1: 0.4); in [0, 1).
  double dropout = 0.4;
  // Processes training together (flags and environment, not TOML; distributed.h).
  DistributedOptions distributed;
  // The original's behaviour (docs/method.md §12.0): unmasked losses (D13), windowed velocity MSE
  // (D14), window-level split (D15), validation with noise, shuffling and drop-last (D16),
  // training drop-last (§4.9), no gradient clipping (§6.5).
  bool compat = false;
  bool drop_last = false;  // drop each epoch's last incomplete training batch (original: true)
  bool resume = false;     // continue from <out>/<module>/last.pt
  bool overwrite = false;  // replace the folders of the modules trained instead of refusing

  ModuleTrainOptions& module(ModuleKind m) { return module_options[static_cast<int>(m)]; }
  const ModuleTrainOptions& module(ModuleKind m) const {
    return module_options[static_cast<int>(m)];
  }
  bool trains(ModuleKind m) const;

  // kBadInput naming the key and the rule broken; also checks the device string's syntax.
  void validate() const;
  // Sections [train], [train.poser|joints|foot_contact|velocity], [data] (key = field name);
  // any other section or key is kBadInput "<file>:<line>: unknown key ...". Values missing from
  // the config keep the defaults above.
  static TrainOptions from_config(const core::Config& config);
  // The effective options as TOML, every key (for model.json); from_config of its parse gives
  // these options back.
  std::string to_toml() const;
  // What a resumed run of module `m` must share with the interrupted one to continue it: its
  // hyperparameters except epochs (which may be raised), data, seed, compat, losses (TOML).
  std::string module_fingerprint(ModuleKind m) const;
};

}  // namespace mp::train
