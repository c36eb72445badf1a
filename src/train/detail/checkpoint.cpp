// Training state files, best-k checkpoint names and logs.
#include "train/detail/checkpoint.h"

#include <torch/torch.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/json.h"
#include "core/tensor_check.h"

namespace mp::train::detail {
namespace {

constexpr const char* kStateFormat = "mobileposer-train-state";
constexpr int64_t kStateVersion = 1;
constexpr int64_t kFixedColumns = 5;  // epoch, train_loss, val_loss, seconds, samples_per_s

// Archive keys may not contain '.', which parameter names do ("linear1.weight").
std::string weight_key(const std::string& name) {
  std::string key = "weights/" + name;
  for (auto& c : key) {
    if (c == '.') c = '/';
  }
  return key;
}

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (size_t i = 0; i < items.size(); ++i) out += (i ? "," : "") + items[i];
  return out;
}

std::vector<std::string> split(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream parts(text);
  for (std::string part; std::getline(parts, part, ',');) {
    if (!part.empty()) out.push_back(part);
  }
  return out;
}

// Shortest text that reads back as the same double; "nan" for non-finite values.
std::string csv_number(double value) {
  if (!std::isfinite(value)) return "nan";
  char buffer[64];
  for (int precision = 6; precision <= 17; ++precision) {
    std::snprintf(buffer, sizeof buffer, "%.*g", precision, value);
    if (std::strtod(buffer, nullptr) == value) break;
  }
  return buffer;
}

TrainState read_state_fields(torch::serialize::InputArchive& archive, const std::string& path) {
  c10::IValue value;
  if (!archive.try_read("format", value) || !value.isString() ||
      value.toStringRef() != kStateFormat) {
    throw Error::bad_input(path + ": not a mobileposer training state (last.pt) file");
  }
  archive.read("version", value);
  MP_CHECK_INPUT(value.toInt() == kStateVersion,
                 path + ": training state version " + std::to_string(value.toInt()) +
                     " is not supported; expected " + std::to_string(kStateVersion));
  TrainState state;
  archive.read("module", value);
  state.module = value.toStringRef();
  archive.read("optimizer_kind", value);
  state.optimizer = value.toStringRef();
  archive.read("fingerprint", value);
  state.fingerprint = value.toStringRef();
  archive.read("epochs_done", value);
  state.epochs_done = value.toInt();
  if (archive.try_read("world_size", value)) state.world_size = value.toInt();
  archive.read("initial_val_loss", value);
  state.initial_val_loss = value.toDouble();
  archive.read("term_names", value);
  state.term_names = split(value.toStringRef());

  at::Tensor best, history;
  archive.read("best", best);
  archive.read("history", history);
  best = best.to(torch::kCPU, torch::kDouble).contiguous();
  history = history.to(torch::kCPU, torch::kDouble).contiguous();
  for (int64_t i = 0; i < best.size(0); ++i) {
    state.best.emplace_back(static_cast<int64_t>(best[i][0].item<double>()),
                            best[i][1].item<double>());
  }
  const int64_t terms = static_cast<int64_t>(state.term_names.size());
  MP_CHECK_INPUT(history.dim() == 2 && history.size(1) == kFixedColumns + 2 * terms,
                 path + ": history: expected " + std::to_string(kFixedColumns + 2 * terms) +
                     " columns, found shape " + core::shape_string(history));
  const auto rows = history.accessor<double, 2>();
  for (int64_t i = 0; i < history.size(0); ++i) {
    EpochRecord r;
    r.epoch = static_cast<int64_t>(rows[i][0]);
    r.train_loss = rows[i][1];
    r.val_loss = rows[i][2];
    r.seconds = rows[i][3];
    r.samples_per_s = rows[i][4];
    for (int64_t k = 0; k < terms; ++k) {
      r.train_terms.push_back(rows[i][kFixedColumns + k]);
      r.val_terms.push_back(rows[i][kFixedColumns + terms + k]);
    }
    state.history.push_back(std::move(r));
  }
  return state;
}

}  // namespace

void save_train_state(const std::string& path, const torch::nn::Module& module,
                      const torch::optim::Optimizer& optimizer, const TrainState& state) {
  torch::serialize::OutputArchive archive;
  archive.write("format", c10::IValue(std::string(kStateFormat)));
  archive.write("version", c10::IValue(kStateVersion));
  archive.write("module", c10::IValue(state.module));
  archive.write("optimizer_kind", c10::IValue(state.optimizer));
  archive.write("fingerprint", c10::IValue(state.fingerprint));
  archive.write("epochs_done", c10::IValue(state.epochs_done));
  archive.write("world_size", c10::IValue(state.world_size));
  archive.write("initial_val_loss", c10::IValue(state.initial_val_loss));
  archive.write("term_names", c10::IValue(join(state.term_names)));

  auto best = torch::zeros({static_cast<int64_t>(state.best.size()), 2}, torch::kDouble);
  for (size_t i = 0; i < state.best.size(); ++i) {
    best[static_cast<int64_t>(i)][0] = static_cast<double>(state.best[i].first);
    best[static_cast<int64_t>(i)][1] = state.best[i].second;
  }
  archive.write("best", best);
  const int64_t terms = static_cast<int64_t>(state.term_names.size());
  auto history = torch::zeros(
      {static_cast<int64_t>(state.history.size()), kFixedColumns + 2 * terms}, torch::kDouble);
  auto rows = history.accessor<double, 2>();
  for (size_t i = 0; i < state.history.size(); ++i) {
    const auto& r = state.history[i];
    MP_CHECK(static_cast<int64_t>(r.train_terms.size()) == terms &&
                 static_cast<int64_t>(r.val_terms.size()) == terms,
             "epoch record term count");
    const auto row = static_cast<int64_t>(i);
    rows[row][0] = static_cast<double>(r.epoch);
    rows[row][1] = r.train_loss;
    rows[row][2] = r.val_loss;
    rows[row][3] = r.seconds;
    rows[row][4] = r.samples_per_s;
    for (int64_t k = 0; k < terms; ++k) {
      rows[row][kFixedColumns + k] = r.train_terms[static_cast<size_t>(k)];
      rows[row][kFixedColumns + terms + k] = r.val_terms[static_cast<size_t>(k)];
    }
  }
  archive.write("history", history);

  for (const auto& item : module.named_parameters(/*recurse=*/true)) {
    archive.write(weight_key(item.key()), item.value().detach());
  }
  for (const auto& item : module.named_buffers(/*recurse=*/true)) {
    archive.write(weight_key(item.key()), item.value().detach(), /*is_buffer=*/true);
  }
  torch::serialize::OutputArchive optimizer_archive;
  optimizer.save(optimizer_archive);
  archive.write("optimizer", optimizer_archive);

  core::AtomicFile file(path);
  archive.save_to(file.temp_path());
  file.commit();
}

TrainState read_train_state(const std::string& path) {
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path, torch::Device(torch::kCPU));
  } catch (const c10::Error&) {
    throw Error::bad_input(path + ": cannot read a training state (last.pt) from it");
  }
  try {
    return read_state_fields(archive, path);
  } catch (const c10::Error& e) {
    throw Error::bad_input(path + ": damaged training state: " + e.what_without_backtrace());
  }
}

TrainState load_train_state(const std::string& path, torch::nn::Module& module,
                            torch::optim::Optimizer& optimizer, const c10::Device& device) {
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path, device);
  } catch (const c10::Error&) {
    throw Error::bad_input(path + ": cannot read a training state (last.pt) from it");
  }
  try {
    TrainState state = read_state_fields(archive, path);
    torch::NoGradGuard no_grad;
    auto targets = module.named_parameters(/*recurse=*/true);
    for (const auto& item : module.named_buffers(/*recurse=*/true))
      targets.insert(item.key(), item.value());
    for (auto& item : targets) {
      at::Tensor stored;
      MP_CHECK_INPUT(archive.try_read(weight_key(item.key()), stored),
                     path + ": " + item.key() + ": missing; expected shape " +
                         core::shape_string(item.value()));
      MP_CHECK_INPUT(stored.sizes() == item.value().sizes(),
                     path + ": " + item.key() + ": expected shape " +
                         core::shape_string(item.value()) + ", found " +
                         core::shape_string(stored));
      item.value().copy_(stored);
    }
    torch::serialize::InputArchive optimizer_archive;
    archive.read("optimizer", optimizer_archive);
    optimizer.load(optimizer_archive);
    return state;
  } catch (const c10::Error& e) {
    throw Error::bad_input(path + ": damaged training state: " + e.what_without_backtrace());
  }
}

std::string best_path(const std::string& dir, int64_t epoch) {
  return dir + "/best-" + std::to_string(epoch) + ".pth";
}

void remove_stray_best_files(const std::string& dir, const TrainState& state) {
  namespace fs = std::filesystem;
  std::set<std::string> keep;
  for (const auto& [epoch, loss] : state.best)
    keep.insert(fs::path(best_path(dir, epoch)).filename().string());
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("best-", 0) == 0 && name.size() > 9 &&
        name.compare(name.size() - 4, 4, ".pth") == 0 && !keep.count(name)) {
      fs::remove(entry.path(), ec);
    }
  }
}

void write_logs(const std::string& dir, const TrainState& state) {
  std::ostringstream jsonl, csv;
  const auto terms_object = [&](const std::vector<double>& values) {
    core::Json out = core::Json::object();
    for (size_t k = 0; k < state.term_names.size(); ++k) out[state.term_names[k]] = values[k];
    return out;
  };
  core::Json initial;
  initial["epoch"] = 0;
  initial["module"] = state.module;
  initial["val_loss"] = state.initial_val_loss;
  jsonl << core::json_text(initial) << "\n";
  csv << "epoch,train_loss,val_loss";
  for (const auto& t : state.term_names) csv << ",train_" << t;
  for (const auto& t : state.term_names) csv << ",val_" << t;
  csv << ",seconds,samples_per_s\n";
  csv << "0,," << csv_number(state.initial_val_loss)
      << std::string(2 * state.term_names.size(), ',') << ",,\n";
  for (const auto& r : state.history) {
    core::Json line;
    line["epoch"] = r.epoch;
    line["module"] = state.module;
    line["train_loss"] = r.train_loss;
    line["val_loss"] = r.val_loss;
    line["train_terms"] = terms_object(r.train_terms);
    line["val_terms"] = terms_object(r.val_terms);
    line["seconds"] = r.seconds;
    line["samples_per_s"] = r.samples_per_s;
    jsonl << core::json_text(line) << "\n";
    csv << r.epoch << "," << csv_number(r.train_loss) << "," << csv_number(r.val_loss);
    for (double v : r.train_terms) csv << "," << csv_number(v);
    for (double v : r.val_terms) csv << "," << csv_number(v);
    csv << "," << csv_number(r.seconds) << "," << csv_number(r.samples_per_s) << "\n";
  }
  core::write_file_atomically(dir + "/log.jsonl", jsonl.str());
  core::write_file_atomically(dir + "/log.csv", csv.str());
}

}  // namespace mp::train::detail
