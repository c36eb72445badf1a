// End to end through the real CLI on 127.0.0.1: `train --nproc 2` against one process with the
// doubled batch, a killed or missing rank stopping the others with a message, and
// `synth --shard I/N` parts read as one against a single synth run.
#include <ATen/ATen.h>
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <thread>

#include "core/constants.h"
#include "core/json.h"
#include "data/amass.h"
#include "data/training_data.h"
#include "io/dataset_file.h"
#include "io/state_dict.h"
#include "support/cli.h"
#include "support/datasets.h"
#include "support/errors.h"
#include "support/files.h"

namespace mp::e2e {
namespace {
namespace fs = std::filesystem;
using mp::testing::binary;
using mp::testing::expect_bad_input;
using mp::testing::read_text;
using mp::testing::run_cli;
using Clock = std::chrono::steady_clock;
using mp::testing::fresh_test_dir;

// Sequences whose lengths are multiples of the 10-frame window, so every window is full and
// each loss is a mean over windows (losses.h): then the gradient of a batch is the
// window-weighted mean of its slices' gradients, which is what the ranks' all-reduce forms.
void write_dataset(const std::string& path, const std::vector<int64_t>& lengths) {
  std::vector<io::SequenceRecord> records;
  for (size_t s = 0; s < lengths.size(); ++s) {
    mp::testing::WavingSequence spec;
    spec.frames = lengths[s];
    spec.phase = static_cast<double>(s);
    spec.acc_phase = static_cast<double>(s);
    records.push_back(mp::testing::waving_record("seq" + std::to_string(s), spec));
  }
  mp::testing::write_builtin_dataset(path, records);
}

// (epoch, train_loss, val_loss) of each line of log.jsonl after epoch 0.
std::vector<std::array<double, 2>> logged_losses(const std::string& path) {
  std::vector<std::array<double, 2>> out;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    const auto record = core::parse_json(line, path);
    if (record["epoch"] == 0) continue;
    out.push_back({core::json_number(record, "train_loss", path),
                   core::json_number(record, "val_loss", path)});
  }
  return out;
}

// A background `mobileposer` with stderr in a file.
struct Background {
  pid_t pid = -1;
  std::string err_path;
  Background(const std::string& args, const std::string& dir, const std::string& env = "") {
    err_path = dir + "/.bg_stderr";
    const std::string command = env + " exec " + binary() + " " + args + " >" + dir +
                                "/.bg_stdout 2>" + err_path + " </dev/null";
    pid = fork();
    if (pid == 0) {
      execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
  }
  std::string err() const { return read_text(err_path); }
  // Exit code, or -1 when still running at the deadline, or 128 + signal.
  int wait_for(double seconds) {
    const auto until = Clock::now() + std::chrono::duration<double>(seconds);
    while (Clock::now() < until) {
      int status = 0;
      if (waitpid(pid, &status, WNOHANG) == pid) {
        pid = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return -1;
  }
  bool wait_for_text(const std::string& text, double seconds) const {
    const auto until = Clock::now() + std::chrono::duration<double>(seconds);
    while (Clock::now() < until) {
      if (err().find(text) != std::string::npos) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return false;
  }
  ~Background() {
    if (pid > 0) {
      kill(pid, SIGKILL);
      waitpid(pid, nullptr, 0);
    }
  }
};

class DistributedE2E : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = fresh_test_dir("distributed_e2e"); }

  // FootContact (the smallest network) without dropout and input noise: those draws come from
  // each rank's own stream, so with them on the runs agree in distribution only.
  std::string train_args(const std::string& out, int64_t batch, int epochs,
                         const std::string& modules = "foot_contact") const {
    return "train --data " + dir_ + "/data.h5 --out " + dir_ + "/" + out + " --module " + modules +
           " --device cpu --threads 1 --no-progress"
           " --set train.epochs=" +
           std::to_string(epochs) +
           " --set train.foot_contact.batch_size=" + std::to_string(batch) +
           " --set train.foot_contact.noise_std=0.0 --set train.dropout=0.0"
           " --set train.keep_best=5 --set data.window=10 --set data.val_fraction=0.0"
           " --set 'data.combos=[\"lw_rp\"]'";
  }

  std::string dir_;
};

TEST_F(DistributedE2E, TwoProcessesReproduceOneProcessWithDoubleBatch) {
  // 11 full windows: a global batch of 4 gives steps of 4, 4 and an uneven tail of 3 (2 + 1).
  write_dataset(dir_ + "/data.h5", {30, 30, 30, 20});
  const auto one = run_cli(train_args("one", 4, 2), dir_);
  ASSERT_EQ(one.exit_code, 0) << one.err;
  // The other modules too (one epoch each), so model.pth and model.json are assembled.
  const auto two = run_cli(train_args("two", 2, 2, "all") +
                               " --set train.poser.epochs=1 --set train.joints.epochs=1"
                               " --set train.velocity.epochs=1 --nproc 2 --timeout 60",
                           dir_);
  ASSERT_EQ(two.exit_code, 0) << two.err;
  // Rank 0 alone reports and writes.
  EXPECT_NE(two.out.find("2 processes"), std::string::npos) << two.out;
  EXPECT_EQ(two.out.find("wrote " + dir_ + "/two/foot_contact/last.pt"),
            two.out.rfind("wrote " + dir_ + "/two/foot_contact/last.pt"));
  EXPECT_EQ(core::read_json_file(dir_ + "/two/model.json")["world_size"], 2);

  // Same logged losses: float32 sums taken in another order (two slices, then the all-reduce).
  const auto a = logged_losses(dir_ + "/one/foot_contact/log.jsonl");
  const auto b = logged_losses(dir_ + "/two/foot_contact/log.jsonl");
  ASSERT_EQ(a.size(), 2u);
  ASSERT_EQ(b.size(), 2u);
  for (size_t e = 0; e < a.size(); ++e) {
    for (int k = 0; k < 2; ++k) EXPECT_NEAR(a[e][k], b[e][k], 1e-5 * std::abs(a[e][k])) << e;
  }
  // Same weights after 6 Adam steps. Tolerance 1e-5 absolute (lr 1e-3): the gradients differ
  // by float32 rounding (~1e-7 relative), which Adam's per-coordinate normalisation g/√v can
  // raise on coordinates whose gradient is near zero; a wrong split, weighting or missing
  // all-reduce moves weights by ~lr = 1e-3 per step.
  const auto wa = io::load_state_dict(dir_ + "/one/foot_contact/best-2.pth");
  const auto wb = io::load_state_dict(dir_ + "/two/foot_contact/best-2.pth");
  ASSERT_EQ(wa.size(), wb.size());
  const auto init = io::load_state_dict(dir_ + "/one/foot_contact/best-1.pth");
  double max_diff = 0, max_moved = 0;
  for (size_t i = 0; i < wa.size(); ++i) {
    ASSERT_EQ(wa[i].first, wb[i].first);
    max_diff = std::max(max_diff, (wa[i].second - wb[i].second).abs().max().item<double>());
    max_moved = std::max(max_moved, (wa[i].second - init[i].second).abs().max().item<double>());
  }
  char diff_text[32];
  std::snprintf(diff_text, sizeof diff_text, "%.3g", max_diff);
  RecordProperty("max_weight_difference", diff_text);
  EXPECT_LT(max_diff, 1e-5);
  EXPECT_GT(max_moved, 1e-4);  // the comparison means something: epoch 2 moved the weights

  // Resume of a distributed run with another process count continues from rank 0's state.
  const auto more = run_cli(train_args("two", 4, 3) + " --resume", dir_);
  ASSERT_EQ(more.exit_code, 0) << more.err;
  EXPECT_NE(more.err.find("written by a run of 2 process(es); resuming with 1"), std::string::npos)
      << more.err;
  EXPECT_EQ(logged_losses(dir_ + "/two/foot_contact/log.jsonl").size(), 3u);
}

TEST_F(DistributedE2E, KilledRankStopsTheOtherWithAMessage) {
  write_dataset(dir_ + "/data.h5", {30, 30, 30, 20});
  const double timeout = 20;
  Background run(train_args("run", 1, 1000) + " --nproc 2 --timeout 20", dir_);
  ASSERT_TRUE(run.wait_for_text("foot_contact epoch 1/1000", 120)) << run.err();
  std::smatch m;
  const std::string err = run.err();
  ASSERT_TRUE(std::regex_search(err, m, std::regex("rank 1 \\(pid ([0-9]+)\\)"))) << err;
  const pid_t rank1 = std::stoi(m[1]);
  const auto killed = Clock::now();
  ASSERT_EQ(kill(rank1, SIGKILL), 0);
  const int code = run.wait_for(timeout + 10);
  const double seconds = std::chrono::duration<double>(Clock::now() - killed).count();
  ASSERT_NE(code, -1) << "still running " << seconds << " s after the kill: " << run.err();
  EXPECT_NE(code, 0);
  EXPECT_LT(seconds, timeout);
  const std::string text = run.err();
  EXPECT_NE(
      text.find("error: train: rank 1 (pid " + std::to_string(rank1) + ") was killed by signal 9"),
      std::string::npos)
      << text;
  // Rank 0's own error names the dead rank (recorded in the store by the launcher).
  EXPECT_NE(text.find("error: rank 0 of 2: "), std::string::npos) << text;
  EXPECT_NE(text.find("failed: rank 1 (pid " + std::to_string(rank1) + ") was killed"),
            std::string::npos)
      << text;
}

// A TCP port free at the moment (bound to 0, read back, released).
int free_port() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  socklen_t size = sizeof addr;
  if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
      getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &size) != 0) {
    close(fd);
    return 0;
  }
  close(fd);
  return ntohs(addr.sin_port);
}

TEST_F(DistributedE2E, MissingRankTimesOutNamingIt) {
  // torchrun conventions without our launcher: rank 0 hosts the store, rank 1 never comes.
  write_dataset(dir_ + "/data.h5", {20});
  const int port = free_port();
  ASSERT_GT(port, 0);
  const auto start = Clock::now();
  Background run(train_args("run", 1, 1) + " --timeout 2", dir_,
                 "RANK=0 WORLD_SIZE=2 LOCAL_RANK=0 LOCAL_WORLD_SIZE=1 MASTER_ADDR=127.0.0.1 "
                 "MASTER_PORT=" +
                     std::to_string(port));
  const int code = run.wait_for(30);
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  ASSERT_NE(code, -1) << run.err();
  EXPECT_EQ(code, 1);
  EXPECT_LT(seconds, 20);
  EXPECT_NE(run.err().find("error: rank 0 of 2: rank(s) 1 did not join the group at 127.0.0.1:" +
                           std::to_string(port) + " within 2 s"),
            std::string::npos)
      << run.err();
  EXPECT_FALSE(fs::exists(dir_ + "/run"));
}

TEST(SynthShardE2E, PartsReadAsOneEqualASingleRun) {
  const std::string dir = fresh_test_dir("synth_shard_e2e");
  for (int i = 0; i < 5; ++i) {
    data::AmassMotion m;
    const int64_t frames = 60 + 30 * i;
    const auto t = at::arange(frames, at::kDouble) / 60.0;
    m.poses = at::zeros({frames, 156}, at::kDouble);
    m.poses.select(1, 0).fill_(-core::kPi / 2);
    m.poses.select(1, 16 * 3 + 2).copy_(0.5 * at::sin((3 + i) * t));
    m.trans = at::zeros({frames, 3}, at::kDouble);
    m.trans.select(1, 0).copy_(t);
    m.betas = at::zeros({16}, at::kDouble);
    m.mocap_framerate = 60;
    m.gender = "male";
    const std::string sub = dir + "/amass/Set" + std::to_string(i % 2) + "/s" + std::to_string(i);
    fs::create_directories(sub);
    data::write_amass_npz(sub + "/clip_poses.npz", m);
  }
  auto r = run_cli("synth --amass " + dir + "/amass --out " + dir + "/all.h5 --no-progress", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  fs::create_directories(dir + "/parts");
  for (int i = 0; i < 3; ++i) {
    r = run_cli("synth --amass " + dir + "/amass --shard " + std::to_string(i) + "/3 --out " + dir +
                    "/parts/part-" + std::to_string(i) + ".h5 --no-progress",
                dir);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  r = run_cli("synth --amass " + dir + "/amass --shard 3/3 --out " + dir + "/x.h5", dir);
  expect_bad_input(r, "--shard 3/3: expected I/N with 0 <= I < N", {dir + "/x.h5"});

  // Parts 0, 1, 2 in order hold the single run's sequences in its order, frame for frame.
  const io::DatasetReader all(dir + "/all.h5");
  std::vector<std::string> names;
  std::vector<at::Tensor> acc, pose;
  for (const auto& path : data::expand_dataset_paths({dir + "/parts"})) {
    const io::DatasetReader part(path);
    EXPECT_GE(part.num_sequences(), 1);
    for (int64_t s = 0; s < part.num_sequences(); ++s) {
      const auto seq = part.read_sequence(s);
      names.push_back(seq.name);
      acc.push_back(seq.acc);
      pose.push_back(seq.pose);
    }
  }
  ASSERT_EQ(names, all.names());
  for (int64_t s = 0; s < all.num_sequences(); ++s) {
    const auto seq = all.read_sequence(s);
    EXPECT_TRUE(at::equal(seq.acc, acc[static_cast<size_t>(s)])) << s;
    EXPECT_TRUE(at::equal(seq.pose, pose[static_cast<size_t>(s)])) << s;
  }
  // The training data of the folder equals the single file's.
  data::TrainingDataOptions options;
  options.combos = {"lw_rp"};
  options.window = 20;
  const data::TrainingData one({dir + "/all.h5"}, options);
  const data::TrainingData parts(data::expand_dataset_paths({dir + "/parts"}), options);
  EXPECT_EQ(one.num_frames(), parts.num_frames());
  ASSERT_EQ(one.train_items().size(), parts.train_items().size());
  const auto a = one.make_batch(one.train_items()), b = parts.make_batch(parts.train_items());
  EXPECT_TRUE(at::equal(a.imu, b.imu));
  EXPECT_TRUE(at::equal(a.pose, b.pose));
}

}  // namespace
}  // namespace mp::e2e
