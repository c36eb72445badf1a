// Training options: defaults, validation, TOML reading and rendering.
#include "train/train_options.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "core/config.h"
#include "core/error.h"

namespace mp::train {
namespace {

// Shortest text that reads back as the same double, TOML-valid (always a '.' or an exponent).
std::string format_double(double value) {
  char buffer[64];
  for (int precision = 6; precision <= 17; ++precision) {
    std::snprintf(buffer, sizeof buffer, "%.*g", precision, value);
    if (std::strtod(buffer, nullptr) == value) break;
  }
  std::string text = buffer;
  if (text.find_first_of(".eEn") == std::string::npos) text += ".0";
  return text;
}

OptimizerKind parse_optimizer(const std::string& name, const std::string& key) {
  if (name == "adam") return OptimizerKind::kAdam;
  if (name == "adamw") return OptimizerKind::kAdamW;
  throw Error::bad_input(key + " = \"" + name + "\": expected \"adam\" or \"adamw\"");
}

const char* velocity_form_name(VelocityLossForm form) {
  return form == VelocityLossForm::kWindowedMse ? "windowed_mse" : "cumulative";
}

// Keys of [train.<module>]; Joints takes no noise (it has no joint input, §6.1).
std::vector<std::string> module_keys(ModuleKind module) {
  std::vector<std::string> keys = {"epochs",       "batch_size",     "lr",       "optimizer",
                                   "weight_decay", "grad_clip_norm", "keep_best"};
  if (module != ModuleKind::kJoints) keys.push_back("noise_std");
  return keys;
}

const std::vector<std::string>& shared_keys() {
  static const std::vector<std::string> keys = {
      "modules",       "epochs",          "batch_size", "lr",   "grad_clip_norm", "dropout",
      "keep_best",     "drop_last",       "device",     "seed", "compat",         "body_model",
      "velocity_loss", "velocity_windows"};
  return keys;
}

const std::vector<std::string>& data_keys() {
  static const std::vector<std::string> keys = {
      "window", "acc_scale", "vel_scale", "combos", "val_fraction", "split_seed", "by_sequence"};
  return keys;
}

void check_device_syntax(const std::string& device) {
  if (device == "auto" || device == "cpu" || device == "cuda") return;
  if (device.rfind("cuda:", 0) == 0 && device.size() > 5 &&
      std::all_of(device.begin() + 5, device.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    return;
  }
  throw Error::bad_input("train.device = \"" + device +
                         "\": expected \"auto\", \"cpu\", \"cuda\" or \"cuda:N\"");
}

// [train.<module>] of the effective options; the fingerprint leaves epochs out.
void add_module_section(core::Config& config, const ModuleTrainOptions& o, ModuleKind m,
                        bool with_epochs) {
  const std::string section = std::string("train.") + module_name(m) + ".";
  if (with_epochs) config.set_int(section + "epochs", o.epochs);
  config.set_int(section + "batch_size", o.batch_size);
  config.set_double(section + "lr", o.lr);
  config.set_string(section + "optimizer", optimizer_name(o.optimizer));
  config.set_double(section + "weight_decay", o.weight_decay);
  config.set_double(section + "grad_clip_norm", o.grad_clip_norm);
  config.set_int(section + "keep_best", o.keep_best);
  if (m != ModuleKind::kJoints) config.set_double(section + "noise_std", o.noise_std);
}

void add_data_section(core::Config& config, const data::TrainingDataOptions& d) {
  config.set_int("data.window", d.window);
  config.set_double("data.acc_scale", d.acc_scale);
  config.set_double("data.vel_scale", d.vel_scale);
  config.set_string_list("data.combos", d.combos);
  config.set_double("data.val_fraction", d.val_fraction);
  config.set_int("data.split_seed", static_cast<int64_t>(d.split_seed));
  config.set_bool("data.by_sequence", d.by_sequence);
}

void add_velocity_loss(core::Config& config, const VelocityLossOptions& v) {
  config.set_string("train.velocity_loss", velocity_form_name(v.form));
  config.set_int_list("train.velocity_windows", v.windows);
}

}  // namespace

const char* optimizer_name(OptimizerKind kind) {
  return kind == OptimizerKind::kAdamW ? "adamw" : "adam";
}

const std::array<ModuleKind, kNumModules>& training_order() {
  static const std::array<ModuleKind, kNumModules> order = {
      ModuleKind::kPoser, ModuleKind::kJoints, ModuleKind::kFootContact, ModuleKind::kVelocity};
  return order;
}

const char* module_name(ModuleKind module) {
  switch (module) {
    case ModuleKind::kPoser:
      return "poser";
    case ModuleKind::kJoints:
      return "joints";
    case ModuleKind::kFootContact:
      return "foot_contact";
    case ModuleKind::kVelocity:
      return "velocity";
  }
  return "?";
}

const char* module_prefix(ModuleKind module) {
  switch (module) {
    case ModuleKind::kPoser:
      return "pose.";
    case ModuleKind::kJoints:
      return "joints.";
    case ModuleKind::kFootContact:
      return "foot_contact.";
    case ModuleKind::kVelocity:
      return "velocity.";
  }
  return "?";
}

ModuleKind parse_module(const std::string& name, const std::string& where) {
  for (const auto m : training_order()) {
    if (name == module_name(m)) return m;
  }
  throw Error::bad_input(where + ": unknown module '" + name +
                         "'; expected all, poser, joints, foot_contact or velocity");
}

std::vector<ModuleKind> parse_modules(const std::vector<std::string>& names,
                                      const std::string& where) {
  MP_CHECK_INPUT(!names.empty(), where + ": no module given; expected all or module names");
  std::array<bool, kNumModules> wanted{};
  for (const auto& name : names) {
    if (name == "all") {
      wanted.fill(true);
    } else {
      wanted[static_cast<int>(parse_module(name, where))] = true;
    }
  }
  std::vector<ModuleKind> out;
  for (const auto m : training_order()) {
    if (wanted[static_cast<int>(m)]) out.push_back(m);
  }
  return out;
}

ModuleTrainOptions default_module_options(ModuleKind module) {
  ModuleTrainOptions o;
  switch (module) {
    case ModuleKind::kPoser:
      o.noise_std = 0.04;
      break;                   // §6.2
    case ModuleKind::kJoints:  // §6.1: AdamW, default decay 0.01
      o.optimizer = OptimizerKind::kAdamW;
      o.weight_decay = 0.01;
      break;
    case ModuleKind::kFootContact:
      o.noise_std = 0.04;
      break;  // §6.3
    case ModuleKind::kVelocity:
      o.noise_std = 0.025;
      break;  // §6.4
  }
  return o;
}

void ModuleTrainOptions::validate(const std::string& section) const {
  MP_CHECK_INPUT(epochs >= 1, section + ".epochs = " + std::to_string(epochs) + ": must be >= 1");
  MP_CHECK_INPUT(batch_size >= 1,
                 section + ".batch_size = " + std::to_string(batch_size) + ": must be >= 1");
  MP_CHECK_INPUT(std::isfinite(lr) && lr > 0,
                 section + ".lr = " + format_double(lr) + ": must be > 0");
  MP_CHECK_INPUT(std::isfinite(weight_decay) && weight_decay >= 0,
                 section + ".weight_decay = " + format_double(weight_decay) + ": must be >= 0");
  MP_CHECK_INPUT(
      std::isfinite(grad_clip_norm) && grad_clip_norm >= 0,
      section + ".grad_clip_norm = " + format_double(grad_clip_norm) + ": must be >= 0 (0 = off)");
  MP_CHECK_INPUT(keep_best >= 1,
                 section + ".keep_best = " + std::to_string(keep_best) + ": must be >= 1");
  MP_CHECK_INPUT(std::isfinite(noise_std) && noise_std >= 0,
                 section + ".noise_std = " + format_double(noise_std) + ": must be >= 0");
}

bool TrainOptions::trains(ModuleKind m) const {
  return std::find(modules.begin(), modules.end(), m) != modules.end();
}

void TrainOptions::validate() const {
  MP_CHECK_INPUT(!data.empty(), "train: no dataset given (--data)");
  for (const auto& path : data) MP_CHECK_INPUT(!path.empty(), "train: --data: empty file name");
  MP_CHECK_INPUT(!out.empty(), "train: no output folder given (--out)");
  MP_CHECK_INPUT(!modules.empty(), "train.modules: no module to train");
  for (const auto m : training_order()) {
    module(m).validate(std::string("train.") + module_name(m));
  }
  MP_CHECK_INPUT(module(ModuleKind::kJoints).noise_std == 0,
                 "train.joints.noise_std: Joints has no joint input; must be 0");
  data_options.validate();
  velocity_loss.validate();
  check_device_syntax(device);
  MP_CHECK_INPUT(std::isfinite(dropout) && dropout >= 0 && dropout < 1,
                 "train.dropout = " + format_double(dropout) + ": must be in [0, 1)");
  distributed.validate();
  MP_CHECK_INPUT(!(resume && overwrite), "train: --resume and --overwrite exclude each other");
}

TrainOptions TrainOptions::from_config(const core::Config& config) {
  config.check_known_sections({"train", "data"});
  std::vector<std::string> train_keys = shared_keys();
  for (const auto m : training_order()) {
    for (const auto& key : module_keys(m))
      train_keys.push_back(std::string(module_name(m)) + "." + key);
  }
  config.check_known_keys("train", train_keys);
  config.check_known_keys("data", data_keys());

  TrainOptions o;
  if (config.has("train.modules")) {
    o.modules = parse_modules(config.get_string_list("train.modules", {}), "train.modules");
  }
  for (const auto m : training_order()) {
    const std::string section = std::string("train.") + module_name(m) + ".";
    auto& mo = o.module(m);
    // Defaults of the module < [train] < [train.<module>].
    for (const std::string& prefix : {std::string("train."), section}) {
      mo.epochs = config.get_int(prefix + "epochs", mo.epochs);
      mo.batch_size = config.get_int(prefix + "batch_size", mo.batch_size);
      mo.lr = config.get_double(prefix + "lr", mo.lr);
      mo.grad_clip_norm = config.get_double(prefix + "grad_clip_norm", mo.grad_clip_norm);
      mo.keep_best = config.get_int(prefix + "keep_best", mo.keep_best);
    }
    if (config.has(section + "optimizer")) {
      mo.optimizer =
          parse_optimizer(config.get_string(section + "optimizer", ""), section + "optimizer");
    }
    mo.weight_decay = config.get_double(section + "weight_decay", mo.weight_decay);
    mo.noise_std = config.get_double(section + "noise_std", mo.noise_std);
  }
  o.drop_last = config.get_bool("train.drop_last", o.drop_last);
  o.dropout = config.get_double("train.dropout", o.dropout);
  o.device = config.get_string("train.device", o.device);
  const int64_t seed = config.get_int("train.seed", static_cast<int64_t>(o.seed));
  MP_CHECK_INPUT(seed >= 0, "train.seed = " + std::to_string(seed) + ": must be >= 0");
  o.seed = static_cast<uint64_t>(seed);
  o.compat = config.get_bool("train.compat", o.compat);
  o.body_model = config.get_string("train.body_model", o.body_model);
  if (config.has("train.velocity_loss")) {
    const std::string form = config.get_string("train.velocity_loss", "");
    if (form == "cumulative") {
      o.velocity_loss.form = VelocityLossForm::kCumulative;
    } else if (form == "windowed_mse") {
      o.velocity_loss.form = VelocityLossForm::kWindowedMse;
    } else {
      throw Error::bad_input("train.velocity_loss = \"" + form +
                             "\": expected \"cumulative\" or \"windowed_mse\"");
    }
  }
  o.velocity_loss.windows = config.get_int_list("train.velocity_windows", o.velocity_loss.windows);

  auto& d = o.data_options;
  d.window = config.get_int("data.window", d.window);
  d.acc_scale = config.get_double("data.acc_scale", d.acc_scale);
  d.vel_scale = config.get_double("data.vel_scale", d.vel_scale);
  d.combos = config.get_string_list("data.combos", d.combos);
  d.val_fraction = config.get_double("data.val_fraction", d.val_fraction);
  const int64_t split_seed = config.get_int("data.split_seed", static_cast<int64_t>(d.split_seed));
  MP_CHECK_INPUT(split_seed >= 0,
                 "data.split_seed = " + std::to_string(split_seed) + ": must be >= 0");
  d.split_seed = static_cast<uint64_t>(split_seed);
  d.by_sequence = config.get_bool("data.by_sequence", d.by_sequence);
  return o;
}

std::string TrainOptions::to_toml() const {
  core::Config config;
  std::vector<std::string> names;
  for (const auto m : modules) names.emplace_back(module_name(m));
  config.set_string_list("train.modules", names);
  config.set_bool("train.drop_last", drop_last);
  config.set_double("train.dropout", dropout);
  config.set_string("train.device", device);
  config.set_int("train.seed", static_cast<int64_t>(seed));
  config.set_bool("train.compat", compat);
  config.set_string("train.body_model", body_model);
  add_velocity_loss(config, velocity_loss);
  for (const auto m : training_order()) add_module_section(config, module(m), m, true);
  add_data_section(config, data_options);
  return config.to_toml();
}

std::string TrainOptions::module_fingerprint(ModuleKind m) const {
  core::Config config;
  add_module_section(config, module(m), m, /*with_epochs=*/false);
  config.set_int("train.seed", static_cast<int64_t>(seed));
  config.set_bool("train.compat", compat);
  config.set_bool("train.drop_last", drop_last);
  config.set_double("train.dropout", dropout);
  if (m == ModuleKind::kPoser) config.set_string("train.body_model", body_model);
  if (m == ModuleKind::kVelocity) add_velocity_loss(config, velocity_loss);
  add_data_section(config, data_options);
  return config.to_toml();
}

}  // namespace mp::train
