// `mobileposer bench train`: training-step throughput (samples/s) of each module on a batch of
// equal-length windows, and the bare LSTM forward + backward of the largest module (Poser) on
// the same batch, so the overhead of data, losses, FK loss and optimizer is visible.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "bench/report.h"
#include "train/distributed.h"

namespace mp::bench {

struct TrainBenchmarkOptions {
  int64_t batch_size = 256;  // windows per step (docs/method.md §6.5); >= 1
  int64_t frames = 125;      // frames per window (§4.4); >= 4
  int repetitions = 5;       // timed steps per module, after one warm-up step; >= 1
  std::vector<std::string> modules = {"all"};  // as --module
  std::string device = "auto";                 // as train.device
  uint64_t seed = 42;
  // bench/reference/original_lstm_step.py: the original's training path for the Poser LSTM
  // (PackedSequence forward + backward, PyTorch) on a batch of the same size and thread count,
  // run once, for the "≥ 10× the original" comparison (minutes per 256-window batch on CPU).
  // Empty or no python3-torch = skipped.
  std::string reference_script;
  std::string python = "/usr/bin/python3";
  void validate() const;
};

BenchmarkReport benchmark_train(const TrainBenchmarkOptions& options);

// `bench train --nproc 1,2`: for each count N, N worker processes on this machine (launch_workers
// with `arguments`, this command line, plus --threads cores/N) time the data-parallel step of
// each module on one global batch split over them: samples/s, the all-reduce wait left after
// backward and its share of the step, and one blocking all-reduce of the whole net's gradient.
BenchmarkReport benchmark_train_distributed(const TrainBenchmarkOptions& options,
                                            const std::vector<int>& nprocs,
                                            const std::vector<std::string>& arguments);
// The workers' side (RANK set): rank 0 writes the timings to `result_path`.
void run_train_benchmark_worker(const TrainBenchmarkOptions& options,
                                const train::DistributedOptions& distributed,
                                const std::string& result_path);

// A consistent synthetic dataset file for benchmarks and tests: `sequences` sequences of
// `frames` frames of smooth sinusoidal joint rotations, joints = FK of them on the built-in
// body, a drifting translation, noisy IMU signals, every slot present, and contact labels that
// follow from the joints (the lower foot is in contact), so FootContact can learn them.
// has_translation = false writes zero translation, as DIP-IMU files have.
void write_synthetic_training_dataset(const std::string& path, int64_t sequences, int64_t frames,
                                      uint64_t seed, bool has_translation = true);

}  // namespace mp::bench
