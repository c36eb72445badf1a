// What a training run fixes before its first step: the seeds of every (module, epoch) and rank,
// and the device named by train.device. The loop that uses them: trainer.cpp.
#pragma once

#include <c10/core/Device.h>

#include <cstdint>
#include <string>

namespace mp::train::detail {

// The epoch of weight initialisation in epoch_seed(); epoch 0 is the initial validation.
constexpr int64_t kInitEpoch = -1;

// Everything random in epoch `epoch` of module `module` (dropout, noise, shuffling) follows from
// this seed alone, so a run resumed at an epoch boundary repeats the uninterrupted one bit for bit.
uint64_t epoch_seed(uint64_t seed, int module, int64_t epoch);

// The random draws of rank r > 0 (dropout, noise) follow their own stream, so the ranks do not
// repeat each other's masks on different windows; rank 0 keeps the single-process stream.
uint64_t rank_seed(uint64_t seed, int rank);

// A device name: "auto" (CUDA when this LibTorch build sees a GPU, else the CPU), "cpu", "cuda" or
// "cuda:N"; kBadInput naming `setting` (train.device, bench --device) when CUDA or device N is not
// available.
c10::Device resolve_device(const std::string& name, const std::string& setting = "train.device");

}  // namespace mp::train::detail
