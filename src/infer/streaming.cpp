// Online inference (docs/method.md §8, D1–D4, §9, D18).
#include "infer/streaming.h"

#include <ATen/ATen.h>
#include <c10/core/GradMode.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <deque>
#include <string>
#include <tuple>
#include <utility>

#include "core/error.h"
#include "core/tensor_check.h"
#include "infer/detail/frame_math.h"
#include "infer/detail/network_kernel.h"
#include "infer/physics_hook.h"
#include "models/mobileposer_net.h"
#include "models/network_sizes.h"
#include "physics/optimizer.h"
#include "physics/sequence.h"

namespace mp::infer {

namespace detail {

struct StreamBuffers {
  std::optional<WindowBuffers> window;
  std::optional<LowLatencyState> low_latency;
  VelocityState velocity;                // kernel path
  models::LstmState reference_velocity;  // straightforward path
  OnlineTranslationState translation;
  std::optional<physics::FixedLagSmoother> physics;
  // The frames the smoother holds (online_lag_frames), oldest first: index and network values.
  std::deque<std::pair<int64_t, FrameValues>> lagged;
};

}  // namespace detail

void StreamingOptions::validate() const {
  MP_CHECK_INPUT(past >= 0, "streaming: past = " + std::to_string(past) + ": must be >= 0");
  MP_CHECK_INPUT(future >= 0, "streaming: future = " + std::to_string(future) + ": must be >= 0");
  // compat's window is past + future with the output at `past`, so it needs a future frame.
  MP_CHECK_INPUT(!compat || future >= 1,
                 "streaming: future = 0: compat needs future >= 1 (window past + future)");
  MP_CHECK_INPUT(!(compat && low_latency),
                 "streaming: compat and low_latency cannot be combined (the original has no "
                 "low-latency mode)");
  MP_CHECK_INPUT(!(compat && physics.optimizer != nullptr &&
                   physics.optimizer->options().online_lag_frames > 0),
                 "streaming: compat and physics.online_lag_frames > 0 cannot be combined (the "
                 "original emits every call)");
  translation.validate();
}

StreamingPipeline::StreamingPipeline(const LoadedModel& model, double floor_y,
                                     StreamingOptions options)
    : model_(model), floor_y_(floor_y), options_(std::move(options)) {
  options_.validate();
  MP_CHECK(model_.net, "streaming pipeline without a network");
  MP_CHECK(!model_.net->is_training(), "streaming needs the network in eval() mode");
  if (options_.compat) options_.translation.compat = true;
  // The kernel works on CPU float32 copies of the weights, whatever the model's device.
  kernel_ = std::make_shared<const detail::NetworkKernel>(model_.net);
}

StreamingPipeline::~StreamingPipeline() = default;

int StreamingPipeline::window_frames() const {
  if (options_.low_latency) return 1;
  return options_.compat ? options_.past + options_.future : options_.past + 1 + options_.future;
}

int StreamingPipeline::output_position() const { return options_.low_latency ? 0 : options_.past; }

int StreamingPipeline::physics_lag_frames() const {
  return options_.physics.optimizer != nullptr
             ? options_.physics.optimizer->options().online_lag_frames
             : 0;
}

int StreamingPipeline::flush_calls() const {
  return (options_.low_latency ? 0 : options_.future) + physics_lag_frames();
}

int StreamingPipeline::network_latency_frames() const {
  return window_frames() - 1 - output_position();
}

int StreamingPipeline::latency_frames() const {
  return network_latency_frames() + physics_lag_frames();
}

int StreamingPipeline::network_warmup_calls() const {
  return options_.low_latency || options_.compat ? 0 : options_.future;
}

int StreamingPipeline::warmup_calls() const {
  return network_warmup_calls() + physics_lag_frames();
}

StreamState::StreamState(const StreamingPipeline& pipeline)
    : pipeline_(&pipeline), buffers_(std::make_unique<detail::StreamBuffers>()) {
  const auto& options = pipeline.options();
  if (options.low_latency) {
    buffers_->low_latency.emplace(*pipeline.kernel());
  } else {
    buffers_->window.emplace(*pipeline.kernel(), pipeline.window_frames());
  }
  if (options.physics.optimizer != nullptr) buffers_->physics.emplace(*options.physics.optimizer);
  if (options.compat) {
    // D4: the original starts from the zero-pose feet, and its reset never restores them.
    buffers_->translation.has_last_feet = true;
    buffers_->translation.last_feet = options.rest_feet;
  }
}

StreamState::~StreamState() = default;
StreamState::StreamState(StreamState&&) noexcept = default;
StreamState& StreamState::operator=(StreamState&&) noexcept = default;

void StreamState::reset() {
  calls_ = 0;
  auto& b = *buffers_;
  if (b.window) b.window->filled = false;
  if (pipeline_->options().compat) {
    // §8.1: only the IMU buffer and the root position (D1, D4: velocity state, feet and physics
    // state survive).
    b.translation.root_y = 0;
    b.translation.root = {0, 0, 0};
    return;
  }
  if (b.low_latency) b.low_latency->reset();
  b.velocity.reset();
  b.reference_velocity = {};
  b.translation.reset();
  if (b.physics) b.physics->reset();
  b.lagged.clear();  // the smoother's held frames went with its reset
}

namespace {

detail::FrameValues reference_window(const StreamingPipeline& pipeline, detail::StreamBuffers& b) {
  // The straightforward path: the full network on the window, output taken at its position.
  const auto& options = pipeline.options();
  const int64_t W = pipeline.window_frames(), O = pipeline.output_position();
  const auto& ring = *b.window;
  const auto window =
      at::from_blob(const_cast<float*>(ring.imu.data()) + ring.head * 60, {1, W, 60}, at::kFloat)
          .clone();
  auto& net = *pipeline.model().net;
  const auto device = pipeline.model().net->parameters().front().device();
  auto out = net.forward(window.to(device), {},
                         options.compat ? b.reference_velocity : models::LstmState{});
  detail::FrameValues values;
  auto copy = [](const at::Tensor& t, float* dst, int64_t n) {
    const auto c = t.to(at::kCPU, at::kFloat).contiguous();
    std::memcpy(dst, c.data_ptr<float>(), sizeof(float) * n);
  };
  copy(out.joints[0][O], values.joints.data(), 72);
  copy(out.pose_r6d[0][O], values.pose_r6d.data(), 96);
  copy(out.contact[0][O], values.contact.data(), 2);
  if (options.compat) {
    copy(out.velocity[0][O], values.velocity.data(), 72);
    b.reference_velocity = out.velocity_state;
  } else {
    const auto unit = at::cat({out.joints[0][O], window[0][O].to(device)}).unsqueeze(0);
    auto v = net.velocity->step(unit, b.reference_velocity);
    copy(v.output[0], values.velocity.data(), 72);
    b.reference_velocity = v.state;
  }
  return values;
}

}  // namespace

std::optional<FrameOutput> step(const StreamingPipeline& pipeline, StreamState& state,
                                const at::Tensor& frame) {
  MP_CHECK_SHAPE(frame, {models::kImuInputSize}, "frame");
  MP_CHECK(state.pipeline_ == &pipeline, "stream state used with another pipeline");
  c10::NoGradGuard no_grad;
  const auto& options = pipeline.options();
  auto& b = *state.buffers_;
  const auto input = frame.to(at::kCPU, at::kFloat).contiguous();
  const float* x = input.data_ptr<float>();
  const int64_t k = state.calls_++;

  detail::FrameValues values;
  int64_t frame_index = k;
  if (options.low_latency) {
    values = detail::forward_low_latency(*pipeline.kernel(), *b.low_latency, x);
  } else {
    detail::push_frame(*pipeline.kernel(), *b.window, x);
    if (k < pipeline.network_warmup_calls()) return std::nullopt;
    frame_index = std::max<int64_t>(0, k - pipeline.network_latency_frames());
    if (options.optimized) {
      values = detail::forward_window(*pipeline.kernel(), *b.window, pipeline.output_position(),
                                      options.compat, b.velocity);
    } else {
      values = reference_window(pipeline, b);
    }
  }

  std::array<float, 216> pose;
  detail::post_process_frame(values.pose_r6d.data(), pose.data());
  // §9: the optimizer refines the emitted frame. The translation is the online fusion (§8) of
  // the network's joints (fused) or of the refined ones (refined), or the optimizer's own
  // (physics, D18(d)).
  const auto source = b.physics ? options.physics.optimizer->options().physics_translation
                                : physics::TranslationSource::kFused;
  std::array<float, 3> physics_tran{};
  if (b.physics) {
    // With the fixed-lag smoother the emitted frame is the one online_lag_frames calls ago.
    b.lagged.emplace_back(frame_index, values);
    if (!refine_frame(*options.physics.optimizer, *b.physics, pose.data(), values.velocity.data(),
                      values.contact.data(), physics_tran.data())) {
      return std::nullopt;
    }
    std::tie(frame_index, values) = b.lagged.front();
    b.lagged.pop_front();
  }
  FrameOutput out;
  out.frame_index = frame_index;
  out.pose_local = at::from_blob(pose.data(), {24, 3, 3}, at::kFloat).clone();
  out.joints =
      b.physics
          ? refined_joints(*options.physics.optimizer, out.pose_local.unsqueeze(0))[0].contiguous()
          : at::from_blob(values.joints.data(), {24, 3}, at::kFloat).clone();
  out.contact_logits = at::from_blob(values.contact.data(), {2}, at::kFloat).clone();
  out.root_velocity = at::from_blob(values.velocity.data(), {3}, at::kFloat).clone();
  if (source == physics::TranslationSource::kPhysics) {
    out.tran = at::tensor({physics_tran[0], physics_tran[1], physics_tran[2]});
  } else {
    const float* joints = source == physics::TranslationSource::kRefined
                              ? out.joints.data_ptr<float>()
                              : values.joints.data();
    const auto root =
        online_translation_step(options.translation, pipeline.floor_y(), b.translation, joints,
                                values.contact.data(), values.velocity.data());
    out.tran = at::tensor(
        {static_cast<float>(root[0]), static_cast<float>(root[1]), static_cast<float>(root[2])});
  }
  return out;
}

std::vector<FrameOutput> run_stream(const StreamingPipeline& pipeline, StreamState& state,
                                    const at::Tensor& imu) {
  MP_CHECK_SHAPE(imu, {-1, models::kImuInputSize}, "imu");
  const int64_t T = imu.size(0);
  MP_CHECK_INPUT(T >= 1, "imu: expected at least one frame, found 0");
  const auto& options = pipeline.options();
  const int64_t pad = pipeline.flush_calls();
  int64_t drop = options.compat ? options.future : 0;
  const auto frames = imu.to(at::kCPU, at::kFloat).contiguous();
  std::vector<FrameOutput> outputs;
  outputs.reserve(T);
  for (int64_t t = 0; t < T + pad; ++t) {
    auto out = step(pipeline, state, frames[std::min(t, T - 1)]);
    if (!out) continue;
    if (drop > 0) {
      --drop;
      continue;
    }
    outputs.push_back(std::move(*out));
  }
  return outputs;
}

Prediction stack_outputs(const std::vector<FrameOutput>& outputs) {
  Prediction p;
  if (outputs.empty()) return p;
  std::vector<at::Tensor> pose, joints, tran, contact;
  for (const auto& o : outputs) {
    pose.push_back(o.pose_local);
    joints.push_back(o.joints);
    tran.push_back(o.tran);
    contact.push_back(o.contact_logits);
  }
  p.pose_local = at::stack(pose);
  p.joints = at::stack(joints);
  p.tran = at::stack(tran);
  p.contact_logits = at::stack(contact);
  return p;
}

}  // namespace mp::infer
