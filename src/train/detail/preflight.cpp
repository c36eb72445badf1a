// Input checks and setup before training (see preflight.h).
#include "train/detail/preflight.h"

#include <torch/torch.h>

#include <algorithm>
#include <filesystem>
#include <string>

#include "core/error.h"
#include "core/log.h"
#include "data/open_dataset.h"
#include "io/state_dict.h"
#include "models/weights.h"
#include "train/detail/checkpoint.h"
#include "train/detail/module_step.h"
#include "train/detail/run_setup.h"

namespace mp::train::detail {
namespace {
namespace fs = std::filesystem;

bool has_prefix(const models::NamedTensors& tensors, const std::string& prefix) {
  return std::any_of(tensors.begin(), tensors.end(),
                     [&](const auto& item) { return item.first.rfind(prefix, 0) == 0; });
}

}  // namespace

Prepared prepare(TrainOptions& options, Context& ctx) {
  Prepared p;
  options.data = data::expand_dataset_paths(options.data);
  ctx.device = resolve_device(options.device);
  if (ctx.device.is_cuda()) {
    // The original trained with TF32 matmuls allowed (§6.5).
    at::globalContext().setAllowTF32CuBLAS(true);
    at::globalContext().setAllowTF32CuDNN(true);
  }
  p.body_model = body::BodyModel::load(options.body_model);
  const auto& body_model = p.body_model;
  ctx.rest_joints =
      body::rest_shape(*body_model, at::Tensor()).joints.to(ctx.device, torch::kFloat);

  for (const auto& path : options.data) {
    const io::DatasetReader reader = data::open_dataset(path);
    p.attributes.push_back(reader.attributes());
    const auto& sha = reader.attributes().body_model_sha256;
    if (!sha.empty() && sha != body_model->sha256()) {
      core::log_warning(path + ": synthesized with body model " + reader.attributes().body_model +
                        " (sha256 " + sha.substr(0, 12) + "…) but the FK loss uses " +
                        body_model->name() + " (sha256 " + body_model->sha256().substr(0, 12) +
                        "…); pass the same --body-model");
    }
  }
  p.data = std::make_unique<data::TrainingData>(options.data, options.data_options);
  const auto& data = *p.data;
  ctx.data = p.data.get();
  MP_CHECK_INPUT(!data.train_items().empty(), options.data.front() + ": no training windows");
  ctx.val_items = &data.val_items();
  if (data.val_items().empty()) {
    core::log_warning("train: no validation windows (data.val_fraction = " +
                      std::to_string(options.data_options.val_fraction) +
                      "); checkpoints are selected on the training windows");
    ctx.val_items = &data.train_items();
  }
  for (const auto m : options.modules) {
    const auto& mo = options.module(m);
    MP_CHECK_INPUT(
        !(options.compat || options.drop_last) ||
            static_cast<int64_t>(data.train_items().size()) >= mo.batch_size * ctx.world(),
        std::string("train.") + module_name(m) + ".batch_size = " + std::to_string(mo.batch_size) +
            (ctx.world() > 1 ? " × " + std::to_string(ctx.world()) + " ranks" : "") +
            ": more than the " + std::to_string(data.train_items().size()) +
            " training windows, so drop-last leaves no step per epoch");
  }

  torch::manual_seed(epoch_seed(options.seed, 0, kInitEpoch));
  ctx.net = models::MobilePoserNet();
  if (options.dropout != models::kRnnDropout) {
    // The same draws in the same order as the composite's constructor, so only dropout differs.
    torch::manual_seed(epoch_seed(options.seed, 0, kInitEpoch));
    auto& net = *ctx.net;
    net.pose = models::Poser(net.replace_module("pose", models::Poser(options.dropout)));
    net.joints = models::Joints(net.replace_module("joints", models::Joints(options.dropout)));
    net.foot_contact = models::FootContact(
        net.replace_module("foot_contact", models::FootContact(options.dropout)));
    net.velocity =
        models::Velocity(net.replace_module("velocity", models::Velocity(options.dropout)));
  }
  auto& sources = p.sources;
  if (!options.init.empty()) {
    const auto tensors = io::load_state_dict(options.init);
    bool any = false;
    for (const auto m : training_order()) {
      if (!has_prefix(tensors, module_prefix(m))) continue;
      models::load_state_dict(module_of(*ctx.net, m), tensors, options.init, module_prefix(m));
      sources[static_cast<int>(m)].path = options.init;
      any = true;
    }
    MP_CHECK_INPUT(any, options.init +
                            ": no MobilePoser weights (no key starts with pose., joints., "
                            "foot_contact. or velocity.)");
    for (const auto m : options.modules) {
      if (sources[static_cast<int>(m)].path.empty()) {
        core::log_warning(options.init + ": has no " + module_name(m) + " weights; " +
                          module_name(m) + " starts from random weights");
      }
    }
  }
  ctx.net->to(ctx.device);
  if (!ctx.writer()) return p;

  for (const auto m : options.modules) {
    const std::string last = options.out + "/" + module_name(m) + "/last.pt";
    if (!fs::exists(last)) continue;
    if (!options.resume && !options.overwrite) {
      throw Error::bad_input(last +
                             ": a training run is already there; pass --resume to continue it or "
                             "--overwrite to replace it");
    }
    if (options.resume) {
      const auto state = read_train_state(last);
      MP_CHECK_INPUT(state.module == module_name(m), last + ": holds the state of module " +
                                                         state.module + ", not " + module_name(m));
      const std::string wanted = optimizer_name(options.module(m).optimizer);
      MP_CHECK_INPUT(state.optimizer == wanted, last + ": optimizer: the run used " +
                                                    state.optimizer + ", the options say " +
                                                    wanted + "; they must match to resume");
    }
  }
  return p;
}

}  // namespace mp::train::detail
