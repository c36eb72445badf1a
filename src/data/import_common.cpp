// Shared importer steps: the converter process, subject folders, NaN filling, rotation
// consistency, records, split outputs and the frame of an import.
#include "data/import_common.h"

#include <ATen/ATen.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <regex>
#include <tuple>
#include <vector>

#include "body/forward_kinematics.h"
#include "core/error.h"
#include "core/log.h"
#include "core/progress.h"
#include "core/resources.h"
#include "core/rotations.h"
#include "core/tensor_check.h"
#include "data/synthesis.h"
#include "io/npz.h"

extern char** environ;

namespace mp::data {
namespace fs = std::filesystem;

// ---- Converter ----

namespace {

std::string env_or(const char* name, const std::string& fallback) {
  const char* value = std::getenv(name);
  return value && *value ? std::string(value) : fallback;
}

std::string needs_python_message(const std::string& what, const std::string& python) {
  return what + ": needs " + python + " with numpy (apt-get install python3-numpy)";
}

bool is_file(const fs::path& path) {
  std::error_code ec;
  return fs::is_regular_file(path, ec);
}

// The converter child; killed and reaped if the importer stops early (an error in a file).
struct ChildProcess {
  pid_t pid = -1;
  ~ChildProcess() {
    if (pid > 0) {
      kill(pid, SIGTERM);
      int status = 0;
      waitpid(pid, &status, 0);
    }
  }
  int wait() {
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    pid = -1;
    return status;
  }
};

struct LineBuffer {
  char* data = nullptr;
  size_t capacity = 0;
  ~LineBuffer() { std::free(data); }
};

struct FileDescriptor {
  int fd = -1;
  ~FileDescriptor() { reset(); }
  void reset() {
    if (fd >= 0) close(fd);
    fd = -1;
  }
};

struct FileCloser {
  void operator()(FILE* f) const {
    if (f) std::fclose(f);
  }
};

}  // namespace

ConverterCommand find_converter(const std::string& what) {
  ConverterCommand command;
  command.python = env_or("MP_PYTHON", "/usr/bin/python3");
  // A bare name is looked up on PATH by posix_spawnp; a path must exist.
  if (command.python.find('/') != std::string::npos && access(command.python.c_str(), X_OK) != 0) {
    throw Error::bad_input(needs_python_message(what, command.python) + "; " + command.python +
                           " not found");
  }
  const std::string explicit_script = env_or("MP_CONVERTER", "");
  if (!explicit_script.empty()) {
    MP_CHECK_INPUT(is_file(explicit_script),
                   what + ": MP_CONVERTER=" + explicit_script + ": no such file");
    command.script = explicit_script;
    return command;
  }
  command.script = core::find_resource("scripts/convert_pickle.py");
  if (!command.script.empty()) return command;
  throw Error::bad_input(what + ": cannot find scripts/convert_pickle.py in " +
                         core::describe_resource_roots() + " (set MP_CONVERTER)");
}

void convert_pickles(const std::string& what, const std::string& root,
                     const std::vector<std::string>& files, const std::string& work_dir,
                     const std::function<void(const ConvertedFile&)>& on_file) {
  const auto converter = find_converter(what);
  const std::string list_path = (fs::path(work_dir) / "files.txt").string();
  const std::string npz_dir = (fs::path(work_dir) / "npz").string();
  {
    std::ofstream list(list_path);
    for (const auto& f : files) {
      MP_CHECK_INPUT(f.find('\n') == std::string::npos && f.find('\t') == std::string::npos,
                     root + ": " + f + ": file names with newlines or tabs are not supported");
      list << f << '\n';
    }
    MP_CHECK(list.good(), "cannot write " + list_path);
  }
  // At most kAhead converted files wait on disk: the converter needs one acknowledgement on its
  // stdin per file taken (a socket, so a converter that died cannot SIGPIPE us).
  constexpr size_t kAhead = 2;
  std::vector<std::string> args = {converter.python,
                                   converter.script,
                                   "--kind",
                                   "auto",
                                   "--tree",
                                   root,
                                   npz_dir,
                                   "--files-from",
                                   list_path,
                                   "--ahead",
                                   std::to_string(kAhead)};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  int pipe_fds[2], ack_fds[2];
  MP_CHECK(pipe(pipe_fds) == 0, std::string("pipe: ") + std::strerror(errno));
  if (socketpair(AF_UNIX, SOCK_STREAM, 0, ack_fds) != 0) {
    close(pipe_fds[0]);
    close(pipe_fds[1]);
    MP_CHECK(false, std::string("socketpair: ") + std::strerror(errno));
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, pipe_fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, ack_fds[1], STDIN_FILENO);
  for (const int fd : {pipe_fds[0], pipe_fds[1], ack_fds[0], ack_fds[1]}) {
    posix_spawn_file_actions_addclose(&actions, fd);
  }
  ChildProcess child;
  const int spawn_error =
      posix_spawnp(&child.pid, converter.python.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(pipe_fds[1]);
  close(ack_fds[1]);
  FileDescriptor ack{ack_fds[0]};
  if (spawn_error != 0) {
    close(pipe_fds[0]);
    child.pid = -1;
    throw Error::bad_input(needs_python_message(what, converter.python) +
                           "; cannot run it: " + std::strerror(spawn_error));
  }
  std::unique_ptr<FILE, FileCloser> in(fdopen(pipe_fds[0], "r"));
  MP_CHECK(in != nullptr, "fdopen failed");

  bool found = false;
  size_t next = 0;
  LineBuffer buffer;
  ssize_t length = 0;
  while ((length = getline(&buffer.data, &buffer.capacity, in.get())) >= 0) {
    std::string text(buffer.data, static_cast<size_t>(length));
    while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
    const auto tab = text.find('\t');
    const std::string tag = text.substr(0, tab);
    const std::string rest = tab == std::string::npos ? "" : text.substr(tab + 1);
    if (tag == "found") {
      found = true;
      continue;
    }
    if (tag != "ok" && tag != "error") continue;  // anything else is informational
    ConvertedFile converted;
    const auto tab2 = rest.find('\t');
    converted.relative = rest.substr(0, tab2);
    MP_CHECK(next < files.size() && converted.relative == files[next],
             "converter reported '" + converted.relative + "' out of order");
    ++next;
    if (tag == "ok") {
      converted.npz = (fs::path(npz_dir) / (converted.relative + ".npz")).string();
    } else {
      converted.error = tab2 == std::string::npos ? "conversion failed" : rest.substr(tab2 + 1);
    }
    on_file(converted);
    if (next + kAhead <= files.size())
      send(ack.fd, "\n", 1, MSG_NOSIGNAL);  // exactly n - kAhead in all
  }
  in.reset();
  ack.reset();
  const int status = child.wait();
  const int code =
      WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  if (!found || code == 3 || code == 127) {
    throw Error::bad_input(needs_python_message(what, converter.python) + " (converter " +
                           converter.script + " exited with status " + std::to_string(code) + ")");
  }
  if (code != 0 || next != files.size()) {
    throw Error::internal(what + ": converter " + converter.script + " stopped after " +
                          std::to_string(next) + " of " + std::to_string(files.size()) +
                          " files (status " + std::to_string(code) + ")");
  }
}

void for_each_converted_pickle(const std::string& source, const std::string& root,
                               const std::vector<std::string>& files,
                               const std::function<void(const ConvertedSource&)>& on_file) {
  const std::string what = "import " + source;
  TempFolder work(source);
  core::Progress progress(what, static_cast<int64_t>(files.size()), "files");
  size_t index = 0;
  convert_pickles(what, root, files, work.path(), [&](const ConvertedFile& converted) {
    const std::string& relative = files[index];
    if (!converted.error.empty()) throw Error::bad_input(converted.error);
    {
      const io::NpzReader npz(converted.npz);
      on_file({index, relative, (fs::path(root) / relative).string(), npz});
    }
    std::error_code ec;
    fs::remove(converted.npz, ec);
    ++index;
    progress.advance();
  });
  progress.finish();
}

std::vector<std::string> list_pickles(const std::string& root, const std::string& folder) {
  std::vector<std::string> pickles;
  std::error_code ec;
  for (const auto& entry :
       std::filesystem::directory_iterator(std::filesystem::path(root) / folder, ec)) {
    if (entry.is_regular_file(ec) && entry.path().extension() == ".pkl") {
      pickles.push_back(folder + "/" + entry.path().filename().string());
    }
  }
  std::sort(pickles.begin(), pickles.end());
  return pickles;
}

std::vector<SubjectPickle> find_subject_pickles(const std::string& root,
                                                const SubjectFolders& folders) {
  std::error_code ec;
  MP_CHECK_INPUT(fs::is_directory(root, ec), root + ": not a folder");
  const std::regex subject_pattern(folders.pattern);
  std::vector<std::pair<std::string, int>> subjects;
  for (const auto& entry : fs::directory_iterator(root, ec)) {
    std::smatch match;
    const std::string name = entry.path().filename().string();
    if (!entry.is_directory(ec) || !std::regex_match(name, match, subject_pattern)) continue;
    const int subject = std::stoi(match[1].str());
    if (subject < 1 || subject > 10) {
      core::log_warning(folders.what + ": " + (fs::path(root) / name).string() + ": not one of " +
                        folders.names + "; ignored");
      continue;
    }
    subjects.emplace_back(name, subject);
  }
  if (subjects.empty()) throw Error::bad_input(root + ": " + folders.missing);
  // The original lists folders and files in file-system order (docs/method.md §12.1).
  std::sort(subjects.begin(), subjects.end(), [&](const auto& a, const auto& b) {
    return folders.by_number ? std::tie(a.second, a.first) < std::tie(b.second, b.first) : a < b;
  });
  std::vector<SubjectPickle> files;
  for (const auto& [name, subject] : subjects) {
    for (auto& p : list_pickles(root, name)) files.push_back({std::move(p), subject});
  }
  if (files.empty()) {
    throw Error::bad_input(root + ": no .pkl files in the " + folders.names + " folders");
  }
  return files;
}

io::DatasetAttributes import_attributes(const std::string& source, bool has_translation,
                                        const body::BodyModel& model,
                                        const std::string& model_path) {
  io::DatasetAttributes attributes;
  attributes.fps = 30;
  attributes.source = source;
  attributes.has_translation = has_translation;
  attributes.sensor_set = "mobileposer";
  attributes.body_model_sha256 = model.sha256();
  attributes.body_model = model.is_builtin() ? "builtin" : model_path;
  return attributes;
}

TempFolder::TempFolder(const std::string& label) {
  std::error_code ec;
  auto base = fs::temp_directory_path(ec);
  if (ec) base = "/tmp";
  std::string pattern = (base / ("mobileposer-" + label + "-XXXXXX")).string();
  std::vector<char> buffer(pattern.begin(), pattern.end());
  buffer.push_back('\0');
  if (!mkdtemp(buffer.data())) {
    throw Error::bad_input(pattern + ": cannot create a temporary folder: " + std::strerror(errno));
  }
  path_ = buffer.data();
}

TempFolder::~TempFolder() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

at::Tensor read_source_array(const io::NpzReader& npz, const std::string& source,
                             const std::string& key, const std::vector<int64_t>& dims,
                             const std::string& expected_keys) {
  if (!npz.has(key)) {
    std::string found;
    for (const auto& k : npz.keys()) found += (found.empty() ? "" : ", ") + k;
    throw Error::bad_input(source + ": " + key + ": missing; expected keys " + expected_keys +
                           ", found [" + found + "]");
  }
  at::Tensor tensor;
  try {
    tensor = npz.tensor(key);
  } catch (const Error& e) {
    throw Error::bad_input(source + ": " + key + ": " + e.what());
  }
  MP_CHECK_INPUT(
      at::isFloatingType(tensor.scalar_type()) || at::isIntegralType(tensor.scalar_type(), false),
      source + ": " + key + ": expected a numeric array");
  tensor = tensor.to(at::kDouble);
  if (!dims.empty()) core::check_shape(tensor, dims, source + ": " + key);
  return tensor;
}

// ---- Pure steps ----

at::Tensor fill_nan_gaps(const at::Tensor& values, int passes) {
  auto x = values.clone();
  const int64_t n = x.size(0);
  if (n < 2) return x;
  for (int pass = 0; pass < passes; ++pass) {
    {  // forward: frame t takes frame t-1's value
      const auto previous = x.narrow(0, 0, n - 1).clone();
      auto current = x.narrow(0, 1, n - 1);
      current.copy_(at::where(current.isnan() & ~previous.isnan(), previous, current));
    }
    {  // backward: frame t takes frame t+1's value
      const auto following = x.narrow(0, 1, n - 1).clone();
      auto current = x.narrow(0, 0, n - 1);
      current.copy_(at::where(current.isnan() & ~following.isnan(), following, current));
    }
  }
  return x;
}

double rotation_dispersion(const at::Tensor& bone, const at::Tensor& sensor) {
  MP_CHECK_SHAPE(bone, {-1, 3, 3}, "bone rotations");
  MP_CHECK_SHAPE(sensor, {bone.size(0), 3, 3}, "sensor rotations");
  if (bone.size(0) == 0) return 0;
  const auto relative = at::matmul(bone.to(at::kDouble).transpose(-1, -2), sensor.to(at::kDouble));
  const auto q = core::matrix_to_quaternion(relative);  // [T,4]
  // q and -q are one rotation: align every sign with frame 0's before averaging.
  auto sign = at::sign((q * q[0]).sum(-1));
  sign = at::where(sign == 0, at::ones_like(sign), sign);
  auto mean = (q * sign.unsqueeze(-1)).mean(0);
  mean = mean / mean.norm().clamp_min(1e-12);
  const auto mean_rotation = core::quaternion_to_matrix(mean);
  const auto deviation = at::matmul(mean_rotation.transpose(-1, -2).unsqueeze(0), relative);
  return core::rotation_angle(deviation).mean().item<double>();
}

std::string check_real_imu(const at::Tensor& acc, const at::Tensor& ori) {
  if (!at::isfinite(acc).all().item<bool>()) return "non-finite values in acc";
  if (!at::isfinite(ori).all().item<bool>()) return "non-finite values in ori";
  const auto ori_d = ori.to(at::kDouble);
  const auto eye = at::eye(3, at::kDouble);
  const auto error =
      (at::matmul(ori_d.transpose(-1, -2), ori_d) - eye).abs().amax({-2, -1});  // [N,5]
  const auto det = at::linalg_det(ori_d);
  const auto bad = (error > 1e-2) | (det <= 0);
  if (bad.any().item<bool>()) {
    const auto index = bad.reshape({-1}).nonzero()[0].item<int64_t>();
    const int64_t slots = ori.size(1);
    return "ori frame " + std::to_string(index / slots) + " slot " + std::to_string(index % slots) +
           " is not a rotation matrix";
  }
  return "";
}

io::SequenceRecord make_real_record(const body::BodyModel& model, const std::string& name,
                                    const at::Tensor& acc, const at::Tensor& ori,
                                    const at::Tensor& pose, const at::Tensor& tran, double fps) {
  const int64_t n = pose.size(0);
  MP_CHECK_SHAPE(pose, {-1, body::kNumJoints, 3, 3}, name + ": pose");
  MP_CHECK_SHAPE(acc, {n, io::kNumSlots, 3}, name + ": acc");
  MP_CHECK_SHAPE(ori, {n, io::kNumSlots, 3, 3}, name + ": ori");
  io::SequenceRecord record;
  record.name = name;
  record.acc = acc.to(at::kFloat).contiguous();
  record.ori = ori.to(at::kFloat).contiguous();
  record.pose = pose.to(at::kFloat).contiguous();
  record.tran = tran.defined() ? tran.to(at::kFloat).contiguous() : at::zeros({n, 3}, at::kFloat);
  MP_CHECK_SHAPE(record.tran, {n, 3}, name + ": tran");
  const auto mean_rest = body::rest_shape(model, at::Tensor());
  record.joints =
      body::forward_kinematics(record.pose, mean_rest.joints, at::Tensor(), model.parents()).joints;
  // Contact from the mean-shape body moved by the real translation (zeros where there is none).
  record.contact =
      foot_contact_labels(record.joints + record.tran.unsqueeze(1), contact_threshold_m(fps));
  record.present = at::ones({n, io::kNumSlots}, at::kByte);
  record.shape = at::zeros({body::kNumBetas}, at::kFloat);
  return record;
}

// ---- Summary and outputs ----

void ImportSummary::skip(const std::string& file, const std::string& category,
                         const std::string& detail) {
  ++skip_counts[category];
  skipped.emplace_back(file, category + ": " + detail);
  core::log_warning("skipped " + file + ": " + category + ": " + detail);
}

std::string split_path(const std::string& prefix, const std::string& split) {
  std::string base = prefix;
  if (base.size() > 3 && base.compare(base.size() - 3, 3, ".h5") == 0) base.resize(base.size() - 3);
  return split.empty() ? base + ".h5" : base + "_" + split + ".h5";
}

void require_source_and_out(const std::string& what, const std::string& source_dir,
                            const std::string& source_hint, const std::string& out_prefix) {
  MP_CHECK_INPUT(!source_dir.empty(), what + ": a source folder (" + source_hint + ") is required");
  MP_CHECK_INPUT(!out_prefix.empty(), what + ": --out is required");
}

SplitOutputs train_test_outputs(const std::string& prefix) {
  return {{"train", split_path(prefix, "train")}, {"test", split_path(prefix, "test")}};
}

SplitWriters::SplitWriters(const std::string& root, const io::DatasetAttributes& attributes)
    : root_(root), attributes_(attributes) {}

void SplitWriters::add_split(const std::string& split, const std::string& path) {
  const auto parent = fs::path(path).parent_path();
  std::error_code ec;
  MP_CHECK_INPUT(parent.empty() || fs::is_directory(parent, ec),
                 path + ": output folder " + parent.string() + " does not exist");
  splits_.push_back({split, path, nullptr, 0});
}

SplitWriters::Split& SplitWriters::find(const std::string& split) {
  for (auto& s : splits_) {
    if (s.name == split) return s;
  }
  MP_CHECK(false, "unknown split " + split);
  return splits_.front();
}

void SplitWriters::count_file(const std::string& split) { ++find(split).files; }

void SplitWriters::append(const std::string& split, const io::SequenceRecord& record) {
  auto& s = find(split);
  // Opened on the first sequence, so a split that receives none leaves no file at all.
  if (!s.writer) s.writer = std::make_unique<io::DatasetWriter>(s.path, attributes_);
  s.writer->append(record);
}

void SplitWriters::close(ImportSummary& summary) {
  bool any = false;
  for (const auto& s : splits_) any = any || (s.writer && s.writer->num_sequences() > 0);
  if (!any) {
    throw Error::bad_input(root_ + ": no usable sequences (" + std::to_string(summary.files) +
                           " files read, all skipped); nothing written");
  }
  for (auto& s : splits_) {
    if (!s.writer) {
      summary.notes.push_back(s.name + " split: no sequences; " + s.path + " not written");
      continue;
    }
    ImportOutput output;
    output.path = s.path;
    output.split = s.name;
    output.files = s.files;
    output.sequences = s.writer->num_sequences();
    output.frames = s.writer->num_frames();
    output.fps = attributes_.fps;
    s.writer->close();
    summary.sequences += output.sequences;
    summary.frames += output.frames;
    summary.outputs.push_back(output);
  }
}

// ---- The frame of an import ----

ImportRun::ImportRun(const std::string& source)
    : source_(source), started_(std::chrono::steady_clock::now()) {
  summary.source = source;
}

std::shared_ptr<const body::BodyModel> ImportRun::load_body(const std::string& path,
                                                            const std::string& builtin_note) const {
  auto model = body::BodyModel::load(path);
  if (model->is_builtin()) {
    core::log_info("import " + source_ + ": no --body-model given: " + builtin_note +
                   " use the built-in body (not SMPL)");
  }
  return model;
}

io::DatasetAttributes ImportRun::attributes(bool has_translation, const body::BodyModel& model,
                                            const std::string& model_path) const {
  return import_attributes(source_, has_translation, model, model_path);
}

SplitWriters& ImportRun::open_outputs(const std::string& root,
                                      const io::DatasetAttributes& attributes,
                                      const SplitOutputs& outputs) {
  MP_CHECK(!writers_, "ImportRun::open_outputs called twice");
  writers_ = std::make_unique<SplitWriters>(root, attributes);
  for (const auto& [split, path] : outputs) writers_->add_split(split, path);
  return *writers_;
}

ImportSummary ImportRun::finish() {
  MP_CHECK(writers_ != nullptr, "ImportRun::finish before open_outputs");
  writers_->close(summary);
  summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
  return summary;
}

}  // namespace mp::data
