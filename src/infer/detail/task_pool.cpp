// Task pool of the inference kernels (see task_pool.h for why not at::parallel_for).
#include "infer/detail/task_pool.h"

#include <ATen/Parallel.h>

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>

namespace mp::infer::detail {

namespace {

thread_local bool g_in_task = false;

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#else
  std::this_thread::yield();
#endif
}

struct Round {
  const std::vector<std::function<void()>>* tasks = nullptr;
  int64_t size = 0;
  std::atomic<int64_t> next{0};
  std::atomic<int64_t> done{0};
  std::mutex error_mutex;
  std::exception_ptr error;
};

// Claims tasks until none is left. A worker that arrives after the round ended claims nothing
// and never touches `tasks` (the caller's vector may be gone by then).
void work(Round& round) {
  g_in_task = true;
  for (int64_t i = round.next.fetch_add(1); i < round.size; i = round.next.fetch_add(1)) {
    try {
      (*round.tasks)[i]();
    } catch (...) {
      std::lock_guard<std::mutex> lock(round.error_mutex);
      if (!round.error) round.error = std::current_exception();
    }
    round.done.fetch_add(1, std::memory_order_release);
  }
  g_in_task = false;
}

class Pool {
 public:
  ~Pool() { stop_workers(); }

  void run(const std::vector<std::function<void()>>& tasks, int workers) {
    // One round at a time: a second stream running concurrently does its round inline.
    std::unique_lock<std::mutex> run_lock(run_mutex_, std::try_to_lock);
    if (!run_lock.owns_lock()) {
      for (const auto& task : tasks) task();
      return;
    }
    if (static_cast<int>(workers_.size()) != workers) {
      stop_workers();
      start_workers(workers);
    }
    auto round = std::make_shared<Round>();
    round->tasks = &tasks;
    round->size = static_cast<int64_t>(tasks.size());
    {
      std::lock_guard<std::mutex> lock(mutex_);
      round_ = round;
      generation_.fetch_add(1, std::memory_order_release);
    }
    wake_.notify_all();
    work(*round);
    // Only tasks already claimed by a worker remain; wait for those.
    while (round->done.load(std::memory_order_acquire) < round->size) std::this_thread::yield();
    if (round->error) std::rethrow_exception(round->error);
  }

 private:
  void start_workers(int count) {
    stop_ = false;
    for (int i = 0; i < count; ++i) workers_.emplace_back([this] { worker_loop(); });
  }

  void stop_workers() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto& t : workers_) t.join();
    workers_.clear();
  }

  void worker_loop() {
    uint64_t seen = generation_.load(std::memory_order_acquire);
    for (;;) {
      // A short spin (~0.1 ms) catches the next round of the same frame without a futex wake-up.
      for (int spin = 0; spin < 2000 && generation_.load(std::memory_order_acquire) == seen;
           ++spin) {
        cpu_relax();
      }
      std::shared_ptr<Round> round;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return stop_ || generation_.load() != seen; });
        if (stop_) return;
        seen = generation_.load();
        round = round_;
      }
      if (round) work(*round);
    }
  }

  std::mutex run_mutex_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::shared_ptr<Round> round_;
  std::atomic<uint64_t> generation_{0};
  bool stop_ = false;
  std::vector<std::thread> workers_;
};

Pool& pool() {
  static Pool instance;
  return instance;
}

}  // namespace

void run_tasks(const std::vector<std::function<void()>>& tasks) {
  const int64_t n = static_cast<int64_t>(tasks.size());
  const int threads = at::get_num_threads();
  if (n <= 1 || threads <= 1 || g_in_task) {
    for (const auto& task : tasks) task();
    return;
  }
  pool().run(tasks, threads - 1);
}

}  // namespace mp::infer::detail
