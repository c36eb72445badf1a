// Process group, collectives with rank-naming errors, the gradient reducer, the batch split and
// the local launcher, on c10d's TCPStore and ProcessGroupGloo (compiled with USE_C10D_GLOO, as
// Debian's LibTorch was; see src/train/CMakeLists.txt).
#include "train/distributed.h"

#include <ATen/ATen.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>
#include <torch/csrc/distributed/c10d/PrefixStore.hpp>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include "core/error.h"
#include "core/interrupt.h"
#include "core/log.h"
#include "core/runtime.h"

extern char** environ;

namespace mp::train {
namespace {
using Clock = std::chrono::steady_clock;
constexpr const char* kKeyPrefix = "mobileposer/";

std::chrono::milliseconds timeout_ms(double seconds) {
  return std::chrono::milliseconds(static_cast<int64_t>(std::ceil(seconds * 1000)));
}

std::string exit_key(int rank) { return std::string(kKeyPrefix) + "exit/" + std::to_string(rank); }
std::string joined_key(int rank) {
  return std::string(kKeyPrefix) + "joined/" + std::to_string(rank);
}

std::string store_text(const std::vector<uint8_t>& bytes) { return {bytes.begin(), bytes.end()}; }
std::vector<uint8_t> store_bytes(const std::string& text) { return {text.begin(), text.end()}; }

// Integer environment variable, or `fallback` when unset.
int env_int(const char* name, int fallback) {
  const char* value = std::getenv(name);
  if (!value || !*value) return fallback;
  char* end = nullptr;
  const long parsed = std::strtol(value, &end, 10);
  MP_CHECK_INPUT(
      *end == '\0' && parsed >= 0 && parsed <= 1 << 20,
      std::string("environment: ") + name + "=" + value + ": expected a non-negative integer");
  return static_cast<int>(parsed);
}

std::string one_line(const std::string& text) {
  std::string out = text.substr(0, text.find('\n'));
  while (!out.empty() && (out.back() == ' ' || out.back() == '\r')) out.pop_back();
  return out;
}

bool is_loopback(const std::string& host) {
  return host == "localhost" || host.rfind("127.", 0) == 0 || host == "::1";
}

std::string describe_status(int status) {
  if (WIFSIGNALED(status)) {
    const int signal = WTERMSIG(status);
    return "was killed by signal " + std::to_string(signal) + " (" + strsignal(signal) + ")";
  }
  return "exited with code " + std::to_string(WEXITSTATUS(status));
}

}  // namespace

void DistributedOptions::validate() const {
  MP_CHECK_INPUT(nproc >= 1, "train: --nproc " + std::to_string(nproc) + ": must be >= 1");
  MP_CHECK_INPUT(nnodes >= 1, "train: --nnodes " + std::to_string(nnodes) + ": must be >= 1");
  MP_CHECK_INPUT(node_rank >= 0 && node_rank < nnodes,
                 "train: --node-rank " + std::to_string(node_rank) + ": must be in [0, " +
                     std::to_string(nnodes) + ")");
  MP_CHECK_INPUT(master_port >= 0 && master_port <= 65535,
                 "train: master port " + std::to_string(master_port) + ": must be in [0, 65535]");
  MP_CHECK_INPUT(!master_addr.empty(), "train: --master: empty address");
  MP_CHECK_INPUT(nnodes == 1 || master_port > 0,
                 "train: --nnodes " + std::to_string(nnodes) +
                     ": give --master ADDR:PORT (node 0's address and a fixed port) on every node");
  MP_CHECK_INPUT(std::isfinite(timeout_s) && timeout_s > 0,
                 "train: --timeout " + std::to_string(timeout_s) + ": must be > 0 seconds");
  MP_CHECK_INPUT(std::isfinite(bucket_mb) && bucket_mb > 0,
                 "train: bucket size " + std::to_string(bucket_mb) + " MiB: must be > 0");
  if (backend == "nccl") {
    // NCCL is CUDA-only; this program links the CPU build unless at::hasCUDA() says otherwise,
    // and even then it was compiled without ProcessGroupNCCL (USE_C10D_NCCL).
    throw Error::bad_input(std::string("train: --backend nccl: ") +
                           (at::hasCUDA()
                                ? "this binary was built without c10d's NCCL process group"
                                : "this LibTorch is a CPU-only build (no CUDA, so no NCCL)") +
                           "; use --backend gloo");
  }
  MP_CHECK_INPUT(backend == "gloo",
                 "train: --backend " + backend + ": expected gloo (or nccl with a CUDA build)");
  if (worker) {
    MP_CHECK_INPUT(world_size >= 1 && rank >= 0 && rank < world_size,
                   "environment: RANK=" + std::to_string(rank) + ", WORLD_SIZE=" +
                       std::to_string(world_size) + ": expected 0 <= RANK < WORLD_SIZE");
    MP_CHECK_INPUT(local_world_size >= 1 && local_rank >= 0 && local_rank < local_world_size,
                   "environment: LOCAL_RANK=" + std::to_string(local_rank) +
                       ", LOCAL_WORLD_SIZE=" + std::to_string(local_world_size) +
                       ": expected 0 <= LOCAL_RANK < LOCAL_WORLD_SIZE");
    MP_CHECK_INPUT(world_size == 1 || master_port > 0,
                   "environment: MASTER_PORT: a worker of " + std::to_string(world_size) +
                       " ranks needs the store's port (MASTER_PORT > 0)");
  }
}

void DistributedOptions::apply_environment() {
  if (!std::getenv("RANK")) return;
  worker = true;
  rank = env_int("RANK", 0);
  world_size = env_int("WORLD_SIZE", 1);
  local_rank = env_int("LOCAL_RANK", rank);
  local_world_size = env_int("LOCAL_WORLD_SIZE", std::max(local_rank + 1, 1));
  if (const char* addr = std::getenv("MASTER_ADDR"); addr && *addr) master_addr = addr;
  master_port = env_int("MASTER_PORT", master_port);
  const char* agent = std::getenv("TORCHELASTIC_USE_AGENT_STORE");
  agent_store = agent && (std::string(agent) == "True" || std::string(agent) == "1");
}

void DistributedOptions::set_master(const std::string& address) {
  const auto colon = address.rfind(':');
  MP_CHECK_INPUT(colon != std::string::npos && colon > 0 && colon + 1 < address.size(),
                 "train: --master " + address + ": expected ADDR:PORT");
  const std::string port = address.substr(colon + 1);
  MP_CHECK_INPUT(port.find_first_not_of("0123456789") == std::string::npos && port.size() <= 5 &&
                     std::stoi(port) <= 65535,
                 "train: --master " + address + ": port must be an integer in [0, 65535]");
  master_addr = address.substr(0, colon);
  master_port = std::stoi(port);
}

int default_worker_threads(const DistributedOptions& options) {
  const int local = options.worker ? options.local_world_size : options.nproc;
  return std::max(1, core::hardware_threads() / std::max(1, local));
}

// ---------------------------------------------------------------------------------------------

struct ProcessGroup::Impl {
  int rank = 0, size = 1;
  std::string where;  // "rank R of W"
  std::string master;
  double timeout_s = 300;
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> group;

  // Who stopped: the exits the launchers recorded, polled briefly since a launcher notices a
  // dead worker about when the sockets close; else the only peer, when there is one.
  std::string culprit() {
    std::string found;
    const auto until = Clock::now() + std::chrono::seconds(3);
    try {
      while (found.empty() && Clock::now() < until) {
        for (int r = 0; r < size; ++r) {
          if (r == rank || !store->check({exit_key(r)})) continue;
          found += (found.empty() ? "" : "; ") + std::string("rank ") + std::to_string(r) + " " +
                   store_text(store->get(exit_key(r)));
        }
        if (found.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
    } catch (const std::exception&) {
      return "the rendezvous store at " + master + " is unreachable, so its host (rank 0 or " +
             "the launcher on node 0) stopped";
    }
    if (!found.empty()) return found;
    if (size == 2) return "rank " + std::to_string(1 - rank) + " stopped or does not answer";
    return "a peer rank stopped or does not answer";
  }

  [[noreturn]] void fail(const std::string& what, const std::exception& e) {
    throw Error::internal(where + ": " + what + " failed: " + culprit() + " (" +
                          one_line(e.what()) + ")");
  }

  void wait(const c10::intrusive_ptr<c10d::Work>& work, const std::string& what) {
    try {
      work->wait();
    } catch (const std::exception& e) {
      fail(what, e);
    }
  }
};

ProcessGroup::ProcessGroup(const DistributedOptions& options) : impl_(std::make_unique<Impl>()) {
  options.validate();
  auto& s = *impl_;
  s.rank = options.rank;
  s.size = options.world_size;
  s.where = "rank " + std::to_string(s.rank) + " of " + std::to_string(s.size);
  s.master = options.master_addr + ":" + std::to_string(options.master_port);
  s.timeout_s = options.timeout_s;
  const auto timeout = timeout_ms(options.timeout_s);

  c10d::TCPStoreOptions store_options;
  store_options.port = static_cast<uint16_t>(options.master_port);
  store_options.isServer = options.rank == 0 && !options.agent_store;
  store_options.waitWorkers = false;
  store_options.timeout = timeout;
  try {
    s.store = c10::make_intrusive<c10d::TCPStore>(options.master_addr, store_options);
  } catch (const std::exception& e) {
    throw Error::internal(
        s.where + ": cannot reach the rendezvous store at " + s.master + " within " +
        std::to_string(static_cast<int>(options.timeout_s)) +
        " s (is rank 0, or the launcher on node 0, running?): " + one_line(e.what()));
  }

  // Our own join step first, so a timeout can say which ranks never came.
  std::vector<std::string> keys;
  for (int r = 0; r < s.size; ++r) keys.push_back(joined_key(r));
  try {
    s.store->set(joined_key(s.rank), store_bytes("1"));
    s.store->wait(keys, timeout);
  } catch (const std::exception& e) {
    std::string missing;
    try {
      for (int r = 0; r < s.size; ++r) {
        if (!s.store->check({joined_key(r)}))
          missing += (missing.empty() ? "" : ", ") + std::to_string(r);
      }
    } catch (const std::exception&) {
      missing = "unknown (the store stopped)";
    }
    throw Error::internal(
        s.where + ": rank(s) " + missing + " did not join the group at " + s.master + " within " +
        std::to_string(static_cast<int>(options.timeout_s)) + " s (" + one_line(e.what()) + ")");
  }

  try {
    auto gloo_options = c10d::ProcessGroupGloo::Options::create(timeout);
    if (const char* ifname = std::getenv("GLOO_SOCKET_IFNAME"); ifname && *ifname) {
      gloo_options->devices.push_back(c10d::ProcessGroupGloo::createDeviceForInterface(ifname));
    } else if (is_loopback(options.master_addr)) {
      gloo_options->devices.push_back(c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1"));
    } else {
      gloo_options->devices.push_back(c10d::ProcessGroupGloo::createDefaultDevice());
    }
    gloo_options->threads = 2;
    auto prefixed =
        c10::make_intrusive<c10d::PrefixStore>(std::string(kKeyPrefix) + "gloo", s.store);
    s.group = c10::make_intrusive<c10d::ProcessGroupGloo>(prefixed, s.rank, s.size, gloo_options);
  } catch (const std::exception& e) {
    s.fail("setting up Gloo", e);
  }
}

ProcessGroup::~ProcessGroup() = default;

int ProcessGroup::rank() const { return impl_->rank; }
int ProcessGroup::size() const { return impl_->size; }

void ProcessGroup::broadcast(std::vector<at::Tensor>& tensors, int root, const std::string& what) {
  if (tensors.empty()) return;
  c10d::BroadcastOptions options;
  options.rootRank = root;
  // One tensor per call: Gloo's broadcast wants equal shapes within a call.
  std::vector<c10::intrusive_ptr<c10d::Work>> works;
  for (auto& t : tensors) {
    MP_CHECK(t.is_contiguous(), "broadcast of a non-contiguous tensor");
    std::vector<at::Tensor> one{t};
    try {
      works.push_back(impl_->group->broadcast(one, options));
    } catch (const std::exception& e) {
      impl_->fail(what, e);
    }
  }
  for (auto& work : works) impl_->wait(work, what);
}

void ProcessGroup::all_reduce_sum(std::vector<at::Tensor>& tensors, const std::string& what) {
  for (auto& t : tensors) {
    std::vector<at::Tensor> one{t};
    c10::intrusive_ptr<c10d::Work> work;
    try {
      work = impl_->group->allreduce(one);
    } catch (const std::exception& e) {
      impl_->fail(what, e);
    }
    impl_->wait(work, what);
  }
}

std::string ProcessGroup::broadcast_bytes(const std::string& bytes, int root,
                                          const std::string& what) {
  std::vector<at::Tensor> size{at::full({1}, static_cast<int64_t>(bytes.size()), at::kLong)};
  broadcast(size, root, what);
  const int64_t n = size[0].item<int64_t>();
  std::vector<at::Tensor> data{at::empty({std::max<int64_t>(n, 1)}, at::kByte)};
  if (rank() == root && n > 0) std::memcpy(data[0].data_ptr(), bytes.data(), bytes.size());
  broadcast(data, root, what);
  return std::string(static_cast<const char*>(data[0].data_ptr()), static_cast<size_t>(n));
}

void ProcessGroup::barrier(const std::string& what) {
  // An all-reduce rather than c10d's barrier, whose Gloo form has no per-call failure message.
  std::vector<at::Tensor> one{at::zeros({1})};
  all_reduce_sum(one, what);
}

void ProcessGroup::agree(std::exception_ptr own, const std::string& what) {
  std::vector<at::Tensor> failed{at::zeros({size()}, at::kInt)};
  if (own) failed[0][rank()] = 1;
  all_reduce_sum(failed, what);
  if (own) std::rethrow_exception(own);
  const auto flags = failed[0].contiguous();
  for (int r = 0; r < size(); ++r) {
    if (flags[r].item<int>() != 0) {
      throw Error::bad_input(impl_->where + ": stopped: rank " + std::to_string(r) + " failed " +
                             what + " (see its error)");
    }
  }
}

// ---------------------------------------------------------------------------------------------

struct GradientReducer::State {
  struct Slot {
    at::Tensor parameter;
    size_t bucket = 0;
    int64_t offset = 0, numel = 0;
    bool ready = false;
    unsigned hook = 0;
  };
  struct Bucket {
    at::Tensor flat;  // float32, the summed gradients of its slots after the all-reduce
    int64_t pending = 0;
    c10::intrusive_ptr<c10d::Work> work;
  };
  ProcessGroup::Impl* group = nullptr;
  std::vector<Slot> slots;
  std::vector<Bucket> buckets;
  size_t next_launch = 0;
  bool active = false;
  std::mutex mutex;

  // Strictly in bucket order, so every rank issues the same sequence of collectives whatever
  // order its backward pass produced the gradients in.
  void launch_ready_locked() {
    while (next_launch < buckets.size() && buckets[next_launch].pending == 0) {
      auto& bucket = buckets[next_launch];
      std::vector<at::Tensor> one{bucket.flat};
      try {
        bucket.work = group->group->allreduce(one);
      } catch (const std::exception& e) {
        group->fail("the gradient all-reduce", e);
      }
      ++next_launch;
    }
  }

  void on_gradient(size_t index, const at::Tensor& grad) {
    std::lock_guard<std::mutex> lock(mutex);
    auto& slot = slots[index];
    if (!active || slot.ready) return;
    buckets[slot.bucket].flat.narrow(0, slot.offset, slot.numel).copy_(grad.reshape({-1}));
    slot.ready = true;
    --buckets[slot.bucket].pending;
    launch_ready_locked();
  }
};

GradientReducer::GradientReducer(ProcessGroup& group, const std::vector<at::Tensor>& parameters,
                                 double bucket_mb)
    : state_(std::make_shared<State>()) {
  auto& s = *state_;
  s.group = group.impl_.get();
  const auto cap = static_cast<int64_t>(bucket_mb * 1024 * 1024 / sizeof(float));
  std::vector<int64_t> bucket_sizes;
  for (auto it = parameters.rbegin(); it != parameters.rend(); ++it) {
    MP_CHECK(it->scalar_type() == at::kFloat && it->device().is_cpu(),
             "gradient all-reduce needs float32 CPU parameters");
    if (bucket_sizes.empty() ||
        (bucket_sizes.back() > 0 && bucket_sizes.back() + it->numel() > cap))
      bucket_sizes.push_back(0);
    State::Slot slot;
    slot.parameter = *it;
    slot.bucket = bucket_sizes.size() - 1;
    slot.offset = bucket_sizes.back();
    slot.numel = it->numel();
    bucket_sizes.back() += it->numel();
    s.slots.push_back(slot);
  }
  for (const int64_t n : bucket_sizes) s.buckets.push_back({at::zeros({n}), 0, {}});
  State* raw = state_.get();
  for (size_t i = 0; i < s.slots.size(); ++i) {
    s.slots[i].hook = s.slots[i].parameter.register_hook(
        [raw, i](const at::Tensor& grad) { raw->on_gradient(i, grad); });
  }
}

GradientReducer::~GradientReducer() {
  for (auto& slot : state_->slots) slot.parameter.remove_hook(slot.hook);
}

int64_t GradientReducer::num_buckets() const {
  return static_cast<int64_t>(state_->buckets.size());
}

void GradientReducer::begin_step() {
  auto& s = *state_;
  std::lock_guard<std::mutex> lock(s.mutex);
  for (auto& slot : s.slots) slot.ready = false;
  for (auto& bucket : s.buckets) {
    bucket.pending = 0;
    bucket.work.reset();
  }
  for (const auto& slot : s.slots) ++s.buckets[slot.bucket].pending;
  s.next_launch = 0;
  s.active = true;
}

void GradientReducer::finish_step() {
  auto& s = *state_;
  const auto start = Clock::now();
  {
    std::lock_guard<std::mutex> lock(s.mutex);
    MP_CHECK(s.active, "finish_step() without begin_step()");
    for (auto& slot : s.slots) {
      if (slot.ready) continue;
      s.buckets[slot.bucket].flat.narrow(0, slot.offset, slot.numel).zero_();
      slot.ready = true;
      --s.buckets[slot.bucket].pending;
    }
    s.launch_ready_locked();
    s.active = false;
  }
  for (auto& bucket : s.buckets) s.group->wait(bucket.work, "the gradient all-reduce");
  at::NoGradGuard no_grad;
  for (auto& slot : s.slots) {
    const auto summed = s.buckets[slot.bucket].flat.narrow(0, slot.offset, slot.numel);
    auto& grad = slot.parameter.mutable_grad();
    if (!grad.defined()) grad = at::empty_like(slot.parameter);
    grad.copy_(summed.view(slot.parameter.sizes()));
  }
  last_wait_s_ = std::chrono::duration<double>(Clock::now() - start).count();
}

// ---------------------------------------------------------------------------------------------

std::vector<data::WindowItem> rank_slice(const std::vector<data::WindowItem>& global_batch,
                                         int rank, int world_size) {
  MP_CHECK(world_size >= 1 && rank >= 0 && rank < world_size, "rank_slice: bad rank");
  const int64_t total = static_cast<int64_t>(global_batch.size());
  const int64_t base = total / world_size, extra = total % world_size;
  const int64_t begin = rank * base + std::min<int64_t>(rank, extra);
  const int64_t count = base + (rank < extra ? 1 : 0);
  return {global_batch.begin() + begin, global_batch.begin() + begin + count};
}

// ---------------------------------------------------------------------------------------------

int launch_workers(const DistributedOptions& options, const std::vector<std::string>& arguments,
                   const std::vector<std::string>& extra_env) {
  options.validate();
  const int world = options.launch_size();
  const auto timeout = timeout_ms(options.timeout_s);

  // Node 0's launcher hosts the store, so it outlives any worker and can tell the others which
  // one stopped.
  c10::intrusive_ptr<c10d::TCPStore> store;
  int port = options.master_port;
  if (options.node_rank == 0) {
    c10d::TCPStoreOptions store_options;
    store_options.port = static_cast<uint16_t>(options.master_port);
    store_options.isServer = true;
    store_options.waitWorkers = false;
    store_options.timeout = timeout;
    try {
      store = c10::make_intrusive<c10d::TCPStore>(options.master_addr, store_options);
    } catch (const std::exception& e) {
      throw Error::bad_input("train: cannot host the rendezvous store on port " +
                             std::to_string(options.master_port) + ": " + one_line(e.what()));
    }
    port = store->getPort();
  }

  std::string self(4096, '\0');
  const ssize_t length = readlink("/proc/self/exe", self.data(), self.size() - 1);
  MP_CHECK(length > 0, "cannot find this program's path (/proc/self/exe)");
  self.resize(static_cast<size_t>(length));

  std::vector<std::string> inherited;
  const std::vector<std::string> ours = {"RANK",
                                         "WORLD_SIZE",
                                         "LOCAL_RANK",
                                         "LOCAL_WORLD_SIZE",
                                         "MASTER_ADDR",
                                         "MASTER_PORT",
                                         "TORCHELASTIC_USE_AGENT_STORE",
                                         "GROUP_RANK"};
  for (char** e = environ; *e; ++e) {
    const std::string entry = *e;
    const std::string name = entry.substr(0, entry.find('='));
    if (std::find(ours.begin(), ours.end(), name) == ours.end()) inherited.push_back(entry);
  }

  std::map<pid_t, int> running;  // pid -> rank
  std::string started;
  for (int local = 0; local < options.nproc; ++local) {
    const int rank = options.node_rank * options.nproc + local;
    std::vector<std::string> env = inherited;
    env.push_back("RANK=" + std::to_string(rank));
    env.push_back("WORLD_SIZE=" + std::to_string(world));
    env.push_back("LOCAL_RANK=" + std::to_string(local));
    env.push_back("LOCAL_WORLD_SIZE=" + std::to_string(options.nproc));
    env.push_back("GROUP_RANK=" + std::to_string(options.node_rank));
    env.push_back("MASTER_ADDR=" + options.master_addr);
    env.push_back("MASTER_PORT=" + std::to_string(port));
    env.push_back("TORCHELASTIC_USE_AGENT_STORE=True");
    env.insert(env.end(), extra_env.begin(), extra_env.end());
    std::vector<char*> envp, argv;
    for (auto& e : env) envp.push_back(e.data());
    envp.push_back(nullptr);
    std::vector<std::string> args = arguments;
    args.insert(args.begin(), self);
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_t pid = 0;
    const int rc = posix_spawn(&pid, self.c_str(), nullptr, nullptr, argv.data(), envp.data());
    if (rc != 0) {
      for (const auto& [p, r] : running) kill(p, SIGTERM);
      throw Error::internal("train: cannot start rank " + std::to_string(rank) + ": " +
                            std::strerror(rc));
    }
    running[pid] = rank;
    started += (started.empty() ? "" : ", ") + std::string("rank ") + std::to_string(rank) +
               " (pid " + std::to_string(pid) + ")";
  }
  core::log_info("train: started " + started + "; store at " + options.master_addr + ":" +
                 std::to_string(port));

  int exit_code = 0;
  std::optional<Clock::time_point> deadline;
  bool terminated = false;
  while (!running.empty()) {
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid > 0 && running.count(pid)) {
      const int rank = running[pid];
      running.erase(pid);
      const bool failed = !WIFEXITED(status) || WEXITSTATUS(status) != 0;
      if (failed) {
        const std::string how = describe_status(status);
        try {
          if (!store) {
            c10d::TCPStoreOptions client;
            client.port = static_cast<uint16_t>(port);
            client.timeout = std::chrono::seconds(5);
            store = c10::make_intrusive<c10d::TCPStore>(options.master_addr, client);
          }
          store->set(exit_key(rank), store_bytes("(pid " + std::to_string(pid) + ") " + how));
        } catch (const std::exception&) {
          // The store host is gone too; the others then report that instead.
        }
        if (exit_code == 0) {
          exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 1;
          if (!WIFEXITED(status) || !terminated) {
            core::write_stderr_line("error: train: rank " + std::to_string(rank) + " (pid " +
                                    std::to_string(pid) + ") " + how +
                                    (running.empty() ? "" : "; stopping the other ranks"));
          }
          deadline = Clock::now() + timeout + std::chrono::seconds(5);
        }
      }
      continue;
    }
    if (pid < 0 && errno == ECHILD) break;
    if (deadline && Clock::now() > *deadline) {
      // The others had the collective timeout to notice the failure themselves.
      for (const auto& [p, r] : running) kill(p, terminated ? SIGKILL : SIGTERM);
      terminated = true;
      deadline = Clock::now() + std::chrono::seconds(5);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (exit_code == 0 && core::interrupted()) return 130;
  return exit_code;
}

}  // namespace mp::train
