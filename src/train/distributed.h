// Data-parallel training on LibTorch's c10d (ProcessGroupGloo over a TCPStore): where a process
// sits in a run (torchrun conventions), joining the group with a timeout, collectives whose
// failures name the rank at fault, the per-rank split of each batch, the bucketed gradient
// all-reduce overlapped with backward, and the launcher of local worker processes.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <exception>
#include <memory>
#include <string>
#include <vector>

#include "data/training_data.h"

namespace mp::train {

// How many processes train together and how they meet. The launcher fields come from flags
// (train --nproc/--nnodes/--node-rank/--master); the worker fields from the environment that
// the launcher, torchrun or a cluster launcher sets (apply_environment()).
struct DistributedOptions {
  int nproc = 1;      // worker processes on this machine (--nproc); >= 1
  int nnodes = 1;     // machines (--nnodes); >= 1
  int node_rank = 0;  // this machine, in [0, nnodes) (--node-rank)
  // Rendezvous store (TCPStore), hosted by the launcher on node 0 (or by rank 0 when an outside
  // launcher sets RANK etc. without TORCHELASTIC_USE_AGENT_STORE). Port 0 = a free port, only
  // when every process is on this machine.
  std::string master_addr = "127.0.0.1";
  int master_port = 0;           // in [0, 65535]
  std::string backend = "gloo";  // "gloo"; "nccl" needs a CUDA build of LibTorch
  // Seconds to wait for the other ranks: joining the group, and each collective (a rank that
  // died is noticed at once through its closed sockets; one that hangs after this). > 0.
  double timeout_s = 300;
  double bucket_mb = 4;  // MiB of gradients per all-reduce bucket (overlap vs. calls); > 0

  // This worker (from RANK, WORLD_SIZE, LOCAL_RANK, LOCAL_WORLD_SIZE).
  int rank = 0, world_size = 1, local_rank = 0, local_world_size = 1;
  bool agent_store = false;  // the store is the launcher's (TORCHELASTIC_USE_AGENT_STORE=True)
  bool worker = false;       // RANK was set: this process is one rank of a group

  // Processes in the whole run as the flags describe it.
  int launch_size() const { return nproc * nnodes; }
  // kBadInput naming the flag or variable and the rule broken.
  void validate() const;
  // Reads RANK, WORLD_SIZE, LOCAL_RANK, LOCAL_WORLD_SIZE, MASTER_ADDR, MASTER_PORT and
  // TORCHELASTIC_USE_AGENT_STORE; RANK set makes this process a worker (kBadInput on values
  // that are not integers or out of range).
  void apply_environment();
  // "ADDR:PORT" -> master_addr, master_port (kBadInput otherwise).
  void set_master(const std::string& address);
};

// Threads per worker when --threads is not given: the cores divided among the local workers.
int default_worker_threads(const DistributedOptions& options);

// One rank's membership of the group. Every collective blocks until done; a failure (a peer
// died or did not answer within the timeout) throws kInternal "rank R of W: <what> failed:
// <who> ..." naming the peer when the launcher recorded its exit or only one peer exists.
class ProcessGroup {
 public:
  // Connects to the store, waits up to timeout_s for every rank (kInternal naming the ranks that
  // did not join), then sets up Gloo between all ranks.
  explicit ProcessGroup(const DistributedOptions& options);
  ~ProcessGroup();
  ProcessGroup(const ProcessGroup&) = delete;
  ProcessGroup& operator=(const ProcessGroup&) = delete;

  int rank() const;
  int size() const;

  // In place, CPU tensors; `what` names the operation in errors.
  void broadcast(std::vector<at::Tensor>& tensors, int root, const std::string& what);
  void all_reduce_sum(std::vector<at::Tensor>& tensors, const std::string& what);
  // Rank `root`'s bytes on every rank.
  std::string broadcast_bytes(const std::string& bytes, int root, const std::string& what);
  void barrier(const std::string& what);
  // Every rank calls it with its own outcome; if any failed, rethrows `own` where it is set and
  // otherwise throws kBadInput "rank R: stopped: rank K failed <what> (see its error)".
  void agree(std::exception_ptr own, const std::string& what);

  struct Impl;

 private:
  friend class GradientReducer;
  std::unique_ptr<Impl> impl_;
};

// Sums the gradients of `parameters` over the ranks in buckets of about bucket_mb: each bucket
// is launched (asynchronously, in the same order on every rank) as soon as the backward pass
// has produced all its gradients, so communication overlaps the rest of the backward pass.
// Parameters are bucketed in reverse order, roughly the order backward produces them.
class GradientReducer {
 public:
  GradientReducer(ProcessGroup& group, const std::vector<at::Tensor>& parameters, double bucket_mb);
  ~GradientReducer();  // removes its hooks
  GradientReducer(const GradientReducer&) = delete;
  GradientReducer& operator=(const GradientReducer&) = delete;

  // Before each backward pass (also when this rank has no batch this step).
  void begin_step();
  // After the backward pass: gradients not produced count as zero, the remaining buckets are
  // launched, all are awaited and each parameter's .grad becomes the sum over ranks.
  void finish_step();
  // Seconds finish_step() waited for communication (the part not hidden behind backward).
  double last_wait_s() const { return last_wait_s_; }
  int64_t num_buckets() const;

  struct State;

 private:
  std::shared_ptr<State> state_;
  double last_wait_s_ = 0;
};

// The distributed sampler. `global_batches` is the single-process epoch (data::batch_groups():
// same seeded shuffle on every rank, so each epoch reshuffles identically everywhere); rank r of
// W takes one contiguous slice of every batch: a full batch of W·B windows gives each rank B,
// the uneven last batch of L windows gives the first L mod W ranks ⌈L/W⌉ and the others ⌊L/W⌋
// (possibly none). The ranks' slices in rank order concatenate to the single-process batch, so
// W ranks × B reproduce one process × W·B. Shards are disjoint and cover every window once.
std::vector<data::WindowItem> rank_slice(const std::vector<data::WindowItem>& global_batch,
                                         int rank, int world_size);

// Starts options.nproc copies of this program with `arguments` (argv[1..], the subcommand
// first) and RANK, WORLD_SIZE, LOCAL_RANK, LOCAL_WORLD_SIZE, MASTER_ADDR, MASTER_PORT set, hosts
// the store on node 0, and waits for them. When a worker fails, its exit is recorded in the
// store (so the others name it) and the rest get timeout_s to stop before they are terminated.
// Returns the exit code of the first worker that failed (1 for a signal), else 0; `extra_env`
// ("NAME=value") goes to every worker.
int launch_workers(const DistributedOptions& options, const std::vector<std::string>& arguments,
                   const std::vector<std::string>& extra_env = {});

}  // namespace mp::train
