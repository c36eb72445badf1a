// model.pth + model.json from the modules' best checkpoints (see model_assembly.h).
#include "train/detail/model_assembly.h"

#include <algorithm>
#include <filesystem>

#include "body/body_model.h"
#include "core/atomic_file.h"
#include "core/json.h"
#include "core/log.h"
#include "io/dataset_file.h"
#include "models/mobileposer_net.h"
#include "models/weights.h"
#include "train/detail/checkpoint.h"
#include "train/detail/module_step.h"

namespace mp::train::detail {
namespace {
namespace fs = std::filesystem;

// {"poser": B, ...}: the batch each process ran per step (× world_size windows per step).
core::Json batch_sizes_json(const TrainOptions& options) {
  core::Json out = core::Json::object();
  for (const auto m : training_order()) out[module_name(m)] = options.module(m).batch_size;
  return out;
}

void write_model_json(const std::string& path, const TrainOptions& options,
                      const data::TrainingData& data,
                      const std::vector<io::DatasetAttributes>& attributes,
                      const body::BodyModel& body, const ModelSources& sources, int world_size) {
  std::vector<std::string> trained, sets, kinds;
  for (const auto m : options.modules) trained.emplace_back(module_name(m));
  for (const auto& a : attributes) {
    if (std::find(sets.begin(), sets.end(), a.sensor_set) == sets.end())
      sets.push_back(a.sensor_set);
    if (std::find(kinds.begin(), kinds.end(), a.source) == kinds.end()) kinds.push_back(a.source);
  }
  core::Json out;
  out["format"] = "mobileposer-model";
  out["version"] = 1;
  out["weights"] = fs::path(path).replace_extension(".pth").filename().string();
  out["fps"] = data.fps();
  out["sensor_set"] = sets.empty() ? "mobileposer" : sets.front();
  auto& combos = out["combos"] = core::Json::array();
  for (const auto& combo : data.combos())
    combos.push_back({{"name", combo.name}, {"slots", combo.slots}});
  out["window"] = options.data_options.window;
  out["acc_scale"] = options.data_options.acc_scale;
  out["vel_scale"] = options.data_options.vel_scale;
  out["modules_trained"] = trained;
  auto& modules = out["modules"] = core::Json::object();
  for (const auto m : training_order()) {
    const auto& s = sources[static_cast<int>(m)];
    modules[module_name(m)] = {{"source", s.path},
                               {"trained", s.trained},
                               {"epochs", s.epochs},
                               {"best_epoch", s.best_epoch},
                               {"best_val_loss", s.best_val_loss}};
  }
  out["data"] = options.data;
  out["data_sources"] = kinds;
  out["init"] = options.init;
  out["body_model"] = body.name();
  out["body_model_sha256"] = body.sha256();
  out["compat"] = options.compat;
  out["seed"] = options.seed;
  out["world_size"] = world_size;
  out["batch_size_per_process"] = batch_sizes_json(options);
  out["config"] = options.to_toml();
  core::write_file_atomically(path, core::json_text(out, 2) + "\n");
}

}  // namespace

void assemble_model(const TrainOptions& options, models::MobilePoserNetImpl& net,
                    const data::TrainingData& data,
                    const std::vector<io::DatasetAttributes>& attributes,
                    const body::BodyModel& body, ModelSources& sources, int world_size,
                    TrainSummary& summary) {
  for (const auto m : training_order()) {
    auto& source = sources[static_cast<int>(m)];
    if (options.trains(m)) continue;
    const std::string last = options.out + "/" + module_name(m) + "/last.pt";
    if (!fs::exists(last)) continue;
    const auto state = read_train_state(last);
    if (state.best.empty()) continue;
    const std::string path =
        best_path(options.out + "/" + module_name(m), state.best.front().first);
    if (!fs::exists(path)) continue;
    source = {path, false, state.epochs_done, state.best.front().first, state.best.front().second};
  }
  for (const auto m : training_order()) {
    const auto& source = sources[static_cast<int>(m)];
    if (source.path.empty()) {
      summary.missing_modules.emplace_back(module_name(m));
    } else if (source.path != options.init) {
      models::load_weights(module_of(net, m), source.path, module_prefix(m));
    }
  }
  if (summary.missing_modules.empty()) {
    summary.model_path = options.out + "/model.pth";
    summary.model_json = options.out + "/model.json";
    models::save_weights(net, summary.model_path);
    write_model_json(summary.model_json, options, data, attributes, body, sources, world_size);
    for (const auto m : training_order()) {
      summary.model_sources.emplace_back(module_name(m), sources[static_cast<int>(m)].path);
    }
  } else {
    std::string list;
    for (const auto& name : summary.missing_modules) list += (list.empty() ? "" : ", ") + name;
    core::log_warning("train: " + options.out + "/model.pth not written: no weights for " + list +
                      " (train them into the same --out or pass --init)");
  }
}

}  // namespace mp::train::detail
