// Training options: defaults, validation, TOML reading and rendering.
#include "train/train_options.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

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

std::string quote(const std::string& text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

std::string string_list(const std::vector<std::string>& items) {
  std::string out = "[";
  for (size_t i = 0; i < items.size(); ++i) out += (i ? ", " : "") + quote(items[i]);
  return out + "]";
}

const char* optimizer_name(OptimizerKind kind) {
  return kind == OptimizerKind::kAdamW ? "adamw" : "adam";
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

std::string module_section_toml(const ModuleTrainOptions& o, ModuleKind m, bool with_epochs) {
  std::ostringstream out;
  out << "[train." << module_name(m) << "]\n";
  if (with_epochs) out << "epochs = " << o.epochs << "\n";
  out << "batch_size = " << o.batch_size << "\n"
      << "lr = " << format_double(o.lr) << "\n"
      << "optimizer = " << quote(optimizer_name(o.optimizer)) << "\n"
      << "weight_decay = " << format_double(o.weight_decay) << "\n"
      << "grad_clip_norm = " << format_double(o.grad_clip_norm) << "\n"
      << "keep_best = " << o.keep_best << "\n";
  if (m != ModuleKind::kJoints) out << "noise_std = " << format_double(o.noise_std) << "\n";
  return out.str();
}

std::string data_section_toml(const data::TrainingDataOptions& d) {
  std::ostringstream out;
  out << "[data]\n"
      << "window = " << d.window << "\n"
      << "acc_scale = " << format_double(d.acc_scale) << "\n"
      << "vel_scale = " << format_double(d.vel_scale) << "\n"
      << "combos = " << string_list(d.combos) << "\n"
      << "val_fraction = " << format_double(d.val_fraction) << "\n"
      << "split_seed = " << d.split_seed << "\n"
      << "by_sequence = " << (d.by_sequence ? "true" : "false") << "\n";
  return out.str();
}

std::string windows_list(const std::vector<int64_t>& windows) {
  std::string out = "[";
  for (size_t i = 0; i < windows.size(); ++i) out += (i ? ", " : "") + std::to_string(windows[i]);
  return out + "]";
}

}  // namespace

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
  std::ostringstream text;
  std::vector<std::string> names;
  for (const auto m : modules) names.emplace_back(module_name(m));
  text << "[train]\n"
       << "modules = " << string_list(names) << "\n"
       << "drop_last = " << (drop_last ? "true" : "false") << "\n"
       << "dropout = " << format_double(dropout) << "\n"
       << "device = " << quote(device) << "\n"
       << "seed = " << seed << "\n"
       << "compat = " << (compat ? "true" : "false") << "\n"
       << "body_model = " << quote(body_model) << "\n"
       << "velocity_loss = " << quote(velocity_form_name(velocity_loss.form)) << "\n"
       << "velocity_windows = " << windows_list(velocity_loss.windows) << "\n";
  for (const auto m : training_order()) text << "\n" << module_section_toml(module(m), m, true);
  text << "\n" << data_section_toml(data_options);
  return text.str();
}

std::string TrainOptions::module_fingerprint(ModuleKind m) const {
  std::ostringstream text;
  text << module_section_toml(module(m), m, /*with_epochs=*/false) << "seed = " << seed << "\n"
       << "compat = " << (compat ? "true" : "false") << "\n"
       << "drop_last = " << (drop_last ? "true" : "false") << "\n"
       << "dropout = " << format_double(dropout) << "\n";
  if (m == ModuleKind::kPoser) text << "body_model = " << quote(body_model) << "\n";
  if (m == ModuleKind::kVelocity) {
    text << "velocity_loss = " << quote(velocity_form_name(velocity_loss.form)) << "\n"
         << "velocity_windows = " << windows_list(velocity_loss.windows) << "\n";
  }
  text << data_section_toml(data_options);
  return text.str();
}

}  // namespace mp::train
