// The training loop on a tiny synthetic dataset: overfitting, bit-identical resume, checkpoint
// assembly into a loadable model.pth, fine-tuning from it, and the bad-input paths (checked
// before anything is written).
#include "train/trainer.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "bench/train/bench_train.h"
#include "core/config.h"
#include "core/error.h"
#include "core/json.h"
#include "core/log.h"
#include "core/progress.h"
#include "core/runtime.h"
#include "io/state_dict.h"
#include "models/mobileposer_net.h"
#include "models/weights.h"
#include "train/detail/checkpoint.h"

namespace mp::train {
namespace {
namespace fs = std::filesystem;
using bench::write_synthetic_training_dataset;

class TrainerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    core::set_progress_mode(core::ProgressMode::kNever);
    core::set_log_level(core::LogLevel::kWarning);
    // One thread: these steps are tiny, and a loaded test machine makes thread hand-offs cost
    // more than they save.
    core::configure_threads(1);
    dir_ = testing::TempDir() + "/trainer_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    data_ = dir_ + "/tiny.h5";
    // 3 sequences × 30 frames, windows of 10, one combo: 9 windows; one sequence validates.
    write_synthetic_training_dataset(data_, 3, 30, 7);
  }

  TrainOptions tiny(std::vector<ModuleKind> modules, const std::string& out = "run") const {
    TrainOptions o;
    o.data = {data_};
    o.out = dir_ + "/" + out;
    o.modules = std::move(modules);
    o.device = "cpu";
    o.data_options.window = 10;
    o.data_options.combos = {"lw_rp"};
    o.data_options.val_fraction = 0.34;
    for (auto& mo : o.module_options) {
      mo.epochs = 1;
      mo.batch_size = 3;
      mo.keep_best = 1;
    }
    return o;
  }

  std::string dir_, data_;
};

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Weights of one module after its last epoch, read back from last.pt.
std::vector<at::Tensor> last_weights(const std::string& path) {
  models::MobilePoserNet net;
  auto& module = *net->foot_contact;
  torch::optim::Adam optimizer(module.parameters());
  detail::load_train_state(path, module, optimizer, torch::kCPU);
  std::vector<at::Tensor> out;
  for (const auto& p : module.parameters()) out.push_back(p.detach().clone());
  return out;
}

TEST_F(TrainerTest, FootContactOverfitsTinyDataset) {
  auto o = tiny({ModuleKind::kFootContact});
  o.data_options.val_fraction = 0;  // validation = the training windows, without noise
  auto& mo = o.module(ModuleKind::kFootContact);
  mo.epochs = 50;
  mo.batch_size = 9;  // all 9 windows in one step
  mo.lr = 1e-2;
  mo.noise_std = 0;
  const auto summary = train(o);
  ASSERT_EQ(summary.modules.size(), 1u);
  const auto& s = summary.modules.front();
  EXPECT_EQ(s.epochs, 50);
  ASSERT_EQ(s.history.size(), 50u);
  // BCE of random logits starts near ln 2 = 0.693; fitting the labels takes it below a tenth.
  EXPECT_GT(s.initial_val_loss, 0.5);
  std::string curve;
  for (const auto& r : s.history) curve += " " + std::to_string(r.val_loss);
  EXPECT_LT(s.best_val_loss, s.initial_val_loss / 10)
      << "initial " << s.initial_val_loss << ", then" << curve;
  EXPECT_TRUE(fs::exists(s.best_checkpoint));
  // keep_best = 1: one best file.
  int best_files = 0;
  for (const auto& e : fs::directory_iterator(o.out + "/foot_contact")) {
    best_files += e.path().filename().string().rfind("best-", 0) == 0;
  }
  EXPECT_EQ(best_files, 1);
  // Only FootContact trained and no --init: no model.pth, and the summary says why.
  EXPECT_TRUE(summary.model_path.empty());
  EXPECT_EQ(summary.missing_modules, (std::vector<std::string>{"poser", "joints", "velocity"}));
}

TEST_F(TrainerTest, ResumeGivesBitIdenticalWeights) {
  auto straight = tiny({ModuleKind::kFootContact}, "straight");
  straight.module(ModuleKind::kFootContact).epochs = 2;
  const auto a = train(straight);

  auto first = tiny({ModuleKind::kFootContact}, "resumed");
  first.module(ModuleKind::kFootContact).epochs = 1;
  train(first);
  auto second = first;
  second.module(ModuleKind::kFootContact).epochs = 2;
  second.resume = true;
  const auto b = train(second);
  EXPECT_EQ(b.modules.front().epochs_run, 1);

  const auto wa = last_weights(straight.out + "/foot_contact/last.pt");
  const auto wb = last_weights(second.out + "/foot_contact/last.pt");
  ASSERT_EQ(wa.size(), wb.size());
  for (size_t i = 0; i < wa.size(); ++i)
    EXPECT_TRUE(torch::equal(wa[i], wb[i])) << "parameter " << i;
  ASSERT_EQ(a.modules.front().history.size(), 2u);
  ASSERT_EQ(b.modules.front().history.size(), 2u);
  for (size_t e = 0; e < 2; ++e) {
    EXPECT_EQ(a.modules.front().history[e].train_loss, b.modules.front().history[e].train_loss);
    EXPECT_EQ(a.modules.front().history[e].val_loss, b.modules.front().history[e].val_loss);
  }
  // The logs of the resumed run list both epochs.
  std::istringstream log(read_text(second.out + "/foot_contact/log.jsonl"));
  std::vector<core::Json> lines;
  for (std::string line; std::getline(log, line);) lines.push_back(core::parse_json(line, "log"));
  ASSERT_EQ(lines.size(), 3u);  // epoch 0 (initial validation loss), 1, 2
  for (size_t e = 0; e < 3; ++e) {
    EXPECT_EQ(lines[e]["epoch"], e);
    EXPECT_EQ(lines[e]["module"], "foot_contact");
  }
  for (size_t e = 1; e < 3; ++e) {
    const auto& record = b.modules.front().history[e - 1];
    EXPECT_EQ(lines[e]["train_loss"].get<double>(), record.train_loss);  // exact round trip
    EXPECT_EQ(lines[e]["val_loss"].get<double>(), record.val_loss);
    EXPECT_EQ(lines[e]["samples_per_s"].get<double>(), record.samples_per_s);
    ASSERT_EQ(lines[e]["val_terms"].size(), record.val_terms.size());
  }
  // A finished module is not trained again.
  const auto c = train(second);
  EXPECT_EQ(c.modules.front().epochs_run, 0);
}

// Fine-tuning (§6.6, §6.7) on data without translation: Joints and Poser trained from --init,
// FootContact and Velocity taken unchanged from it, all assembled into one loadable model.pth.
// (Training all four modules from scratch runs in tests/e2e/train_e2e_test.cpp.)
TEST_F(TrainerTest, FineTunesFromInitAndAssemblesLoadableModel) {
  torch::manual_seed(3);
  models::MobilePoserNet base;
  const std::string init = dir_ + "/base.pth";
  models::save_weights(*base, init);
  const std::string real = dir_ + "/real.h5";
  write_synthetic_training_dataset(real, 3, 30, 9, /*has_translation=*/false);
  auto fine = tiny({ModuleKind::kPoser, ModuleKind::kJoints}, "fine");
  fine.data = {real};
  fine.init = init;
  for (auto& mo : fine.module_options) mo.lr = 5e-5;
  const auto tuned = train(fine);
  ASSERT_EQ(tuned.model_path, dir_ + "/fine/model.pth");
  ASSERT_EQ(tuned.modules.size(), 2u);
  EXPECT_EQ(tuned.modules[0].module, ModuleKind::kPoser);  // the method's order (§6.6)
  EXPECT_EQ(tuned.modules[0].term_names, (std::vector<std::string>{"r6d", "jerk", "joints"}));
  EXPECT_EQ(tuned.modules[1].term_names, (std::vector<std::string>{"mse", "acc"}));

  models::MobilePoserNet after;
  ASSERT_NO_THROW(models::load_weights(*after, tuned.model_path));
  EXPECT_TRUE(torch::equal(after->foot_contact->footcontact->linear2->weight,
                           base->foot_contact->footcontact->linear2->weight));
  EXPECT_TRUE(torch::equal(after->velocity->vel->rnn->all_weights()[0],
                           base->velocity->vel->rnn->all_weights()[0]));
  EXPECT_FALSE(
      torch::equal(after->joints->joints->linear1->weight, base->joints->joints->linear1->weight));
  // model.pth holds the best Poser checkpoint, whose keys carry the combined net's prefix.
  models::Poser poser;
  models::load_weights(*poser, tuned.modules[0].best_checkpoint, "pose.");
  EXPECT_TRUE(torch::equal(poser->pose->linear1->weight, after->pose->pose->linear1->weight));

  const auto json = core::read_json_file(tuned.model_json);
  EXPECT_EQ(json["format"], "mobileposer-model");
  EXPECT_EQ(json["version"], 1);
  EXPECT_EQ(json["weights"], "model.pth");
  EXPECT_EQ(json["combos"], core::parse_json(R"([{"name": "lw_rp", "slots": [0, 3]}])", "want"));
  EXPECT_EQ(json["body_model_sha256"].get<std::string>().size(), 64u);  // hex SHA-256
  EXPECT_EQ(json["modules_trained"], core::Json::array({"poser", "joints"}));
  const auto& foot_contact = json["modules"]["foot_contact"];
  EXPECT_EQ(foot_contact["source"], init);
  EXPECT_EQ(foot_contact["trained"], false);
  EXPECT_TRUE(foot_contact["best_val_loss"].is_null());  // not trained: NaN
  const auto& poser_source = json["modules"]["poser"];
  EXPECT_EQ(poser_source["trained"], true);
  EXPECT_EQ(poser_source["epochs"], tuned.modules[0].epochs);
  EXPECT_EQ(poser_source["best_val_loss"].get<double>(), tuned.modules[0].best_val_loss);
  EXPECT_EQ(json["init"], init);
  EXPECT_EQ(json["world_size"], 1);
  EXPECT_EQ(json["batch_size_per_process"]["poser"], fine.module(ModuleKind::kPoser).batch_size);
  // The echoed config reads back as the options the run used.
  const auto config = TrainOptions::from_config(
      core::Config::parse(json["config"].get<std::string>(), "model.json config"));
  EXPECT_EQ(config.to_toml(), fine.to_toml());
  for (const char* m : {"poser", "joints"}) {
    EXPECT_TRUE(fs::exists(dir_ + "/fine/" + m + "/log.csv")) << m;
    EXPECT_TRUE(fs::exists(dir_ + "/fine/" + m + "/last.pt")) << m;
  }
  EXPECT_FALSE(fs::exists(dir_ + "/fine/velocity"));
}

TEST_F(TrainerTest, NonFiniteLossStopsAndKeepsLastGoodCheckpoint) {
  auto o = tiny({ModuleKind::kFootContact});
  o.module(ModuleKind::kFootContact).batch_size = 1;  // 6 steps per epoch
  train(o);
  auto diverging = o;
  diverging.resume = true;
  diverging.module(ModuleKind::kFootContact).epochs = 2;
  diverging.module(ModuleKind::kFootContact).lr = 1e38;  // the first step overflows the weights
  diverging.module(ModuleKind::kFootContact).grad_clip_norm = 0;
  try {
    train(diverging);
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("train: foot_contact: "), std::string::npos) << message;
    EXPECT_NE(message.find(" at epoch 2, step "), std::string::npos) << message;
    EXPECT_NE(message.find("last.pt (epoch 1) is kept"), std::string::npos) << message;
  }
  const auto state = detail::read_train_state(o.out + "/foot_contact/last.pt");
  EXPECT_EQ(state.epochs_done, 1);
  ASSERT_EQ(state.best.size(), 1u);
  EXPECT_TRUE(fs::exists(o.out + "/foot_contact/best-1.pth"));
}

std::string train_error(const TrainOptions& o) {
  try {
    train(o);
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::kBadInput) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no error";
  return "";
}

TEST_F(TrainerTest, BadInputFailsBeforeWritingAnything) {
  auto o = tiny({ModuleKind::kFootContact});
  o.data = {dir_ + "/missing.h5"};
  EXPECT_NE(train_error(o).find(dir_ + "/missing.h5"), std::string::npos);
  EXPECT_FALSE(fs::exists(o.out));

  // An --init file whose shapes do not match the network.
  const std::string bad = dir_ + "/bad.pth";
  io::save_state_dict(bad, {{"foot_contact.footcontact.linear1.weight", torch::zeros({64, 10})}});
  o = tiny({ModuleKind::kFootContact});
  o.init = bad;
  const auto message = train_error(o);
  EXPECT_NE(
      message.find(
          bad +
          ": foot_contact.footcontact.linear1.weight: expected shape [64,132], found [64,10]"),
      std::string::npos)
      << message;
  EXPECT_FALSE(fs::exists(o.out));

  // Velocity needs translation targets.
  const std::string real = dir_ + "/real.h5";
  write_synthetic_training_dataset(real, 2, 30, 3, /*has_translation=*/false);
  o = tiny({ModuleKind::kVelocity});
  o.data = {real};
  EXPECT_NE(train_error(o).find("has no translation"), std::string::npos);
  EXPECT_FALSE(fs::exists(o.out));

  if (!torch::cuda::is_available()) {
    o = tiny({ModuleKind::kFootContact});
    o.device = "cuda";
    EXPECT_NE(train_error(o).find("CUDA is not available"), std::string::npos);
  }
}

TEST_F(TrainerTest, RefusesToOverwriteAnExistingRun) {
  auto o = tiny({ModuleKind::kFootContact});
  train(o);
  EXPECT_NE(train_error(o).find("--resume"), std::string::npos);
  o.overwrite = true;
  EXPECT_NO_THROW(train(o));
}

}  // namespace
}  // namespace mp::train
