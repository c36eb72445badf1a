// The inference kernels' thread pool: runs a round of independent tasks on the calling thread
// plus (threads − 1) persistent workers. Unlike an OpenMP region, the caller never waits for a
// worker that has not started: tasks are claimed one by one, so on a busy machine a descheduled
// worker only means the caller does more of the round itself.
#pragma once

#include <functional>
#include <vector>

namespace mp::infer::detail {

// Runs every task once and returns when all have finished. Uses at::get_num_threads() threads in
// total (workers are started or resized on demand). Called from inside a task, runs inline. The
// first exception thrown by a task is rethrown here after the round.
void run_tasks(const std::vector<std::function<void()>>& tasks);

}  // namespace mp::infer::detail
