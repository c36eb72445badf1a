// Streaming inference: window semantics, warm-up, causality, compat, low latency, reset, and the
// optimized window kernel against the straightforward full forward (docs/method.md §8, D1–D4).
#include "infer/streaming.h"

#include <ATen/ATen.h>
#include <c10/core/GradMode.h>
#include <gtest/gtest.h>
#include <torch/nn/modules/rnn.h>

#include <vector>

#include "body/body_model.h"
#include "core/error.h"
#include "infer/physics_hook.h"
#include "models/mobileposer_net.h"
#include "models/post_process.h"
#include "physics/optimizer.h"
#include "support/models.h"
#include "support/tensors.h"

namespace mp::infer {
namespace {

using mp::testing::masked_imu;
using mp::testing::max_diff;
using mp::testing::seeded_model;

void expect_close(const FrameOutput& a, const FrameOutput& b, double tol) {
  EXPECT_EQ(a.frame_index, b.frame_index);
  EXPECT_LT(max_diff(a.joints, b.joints), tol) << "frame " << a.frame_index;
  EXPECT_LT(max_diff(a.pose_local, b.pose_local), tol) << "frame " << a.frame_index;
  EXPECT_LT(max_diff(a.contact_logits, b.contact_logits), tol) << "frame " << a.frame_index;
  EXPECT_LT(max_diff(a.tran, b.tran), tol) << "frame " << a.frame_index;
}

StreamingOptions small_window(int past, int future) {
  StreamingOptions o;
  o.past = past;
  o.future = future;
  return o;
}

TEST(StreamingPipeline, ReportsTheDefaultAndCompatWindows) {
  const auto model = seeded_model();
  const StreamingPipeline by_default(model, -0.9, {});
  EXPECT_EQ(by_default.window_frames(), 46);
  EXPECT_EQ(by_default.output_position(), 40);
  EXPECT_EQ(by_default.latency_frames(), 5);
  EXPECT_EQ(by_default.warmup_calls(), 5);
  StreamingOptions compat;
  compat.compat = true;
  const StreamingPipeline original(model, -0.9, compat);
  EXPECT_EQ(original.window_frames(), 45);
  EXPECT_EQ(original.output_position(), 40);
  EXPECT_EQ(original.latency_frames(), 4);  // 4 frames of look-ahead, not 5 (D3)
  EXPECT_EQ(original.warmup_calls(), 0);
  StreamingOptions low;
  low.low_latency = true;
  EXPECT_EQ(StreamingPipeline(model, -0.9, low).latency_frames(), 0);
  low.compat = true;
  EXPECT_THROW(StreamingPipeline(model, -0.9, low), Error);
}

// The optimized window kernel against the straightforward LibTorch path on a small window (9
// frames, so that path stays fast); 20 frames wrap the ring twice.
void expect_optimized_window_matches_full_forward(const LoadedModel& model) {
  const auto imu = masked_imu(20);
  const StreamingPipeline fast(model, -0.9, small_window(6, 2));
  auto slow_options = small_window(6, 2);
  slow_options.optimized = false;
  const StreamingPipeline slow(model, -0.9, slow_options);
  StreamState a(fast), b(slow);
  const auto x = run_stream(fast, a, imu), y = run_stream(slow, b, imu);
  ASSERT_EQ(x.size(), 20u);
  ASSERT_EQ(y.size(), 20u);
  for (size_t i = 0; i < x.size(); ++i) expect_close(x[i], y[i], 1e-5);
}

TEST(Streaming, OptimizedWindowEqualsTheFullForwardOfEveryWindow) {
  expect_optimized_window_matches_full_forward(seeded_model());
}

TEST(Streaming, OptimizedWindowHandlesModulesOfDifferentHiddenSizes) {
  // Each module's buffers must use its own hidden size (the published net has three 256s).
  expect_optimized_window_matches_full_forward(
      seeded_model(7, mp::testing::distinct_hidden_sizes()));
}

TEST(Streaming, OptimizedDefaultWindowEqualsTheFullForward) {
  // The real 46-frame window for a few frames (each straightforward call runs the whole net).
  const auto model = seeded_model();
  const auto imu = masked_imu(8);
  const StreamingPipeline fast(model, -0.9, {});
  StreamingOptions slow_options;
  slow_options.optimized = false;
  const StreamingPipeline slow(model, -0.9, slow_options);
  StreamState a(fast), b(slow);
  for (int64_t t = 0; t < 8; ++t) {
    const auto x = step(fast, a, imu[t]), y = step(slow, b, imu[t]);
    ASSERT_EQ(x.has_value(), y.has_value());
    if (x) expect_close(*x, *y, 1e-5);
  }
}

TEST(Streaming, WindowOutputIsTheNetworkOnTheWindowAtPositionPast) {
  // Independent check of the window contents: call k sees frames k−8 … k (frame 0 repeated before
  // the start) and reports window position 6 = frame k − 2.
  c10::NoGradGuard no_grad;
  const auto model = seeded_model();
  const auto imu = masked_imu(12);
  const StreamingPipeline pipeline(model, -0.9, small_window(6, 2));
  StreamState state(pipeline);
  for (int64_t k = 0; k < 12; ++k) {
    const auto out = step(pipeline, state, imu[k]);
    if (k < 2) {
      EXPECT_FALSE(out.has_value()) << "call " << k;  // the first F calls emit nothing
      continue;
    }
    ASSERT_TRUE(out.has_value());
    EXPECT_EQ(out->frame_index, k - 2);
    std::vector<int64_t> rows;
    for (int64_t p = 0; p < 9; ++p) rows.push_back(std::max<int64_t>(0, k - 8 + p));
    const auto window = imu.index_select(0, at::tensor(rows)).unsqueeze(0);
    const auto ref = model.net->forward(window);
    EXPECT_LT(max_diff(out->joints.reshape({72}), ref.joints[0][6]), 1e-5);
    EXPECT_LT(max_diff(out->contact_logits, ref.contact[0][6]), 1e-5);
    EXPECT_LT(max_diff(out->pose_local, ref.pose[0][6]), 1e-5);
  }
}

TEST(Streaming, RunStreamReturnsOneOutputPerInputFrame) {
  const auto model = seeded_model();
  const StreamingPipeline pipeline(model, -0.9, small_window(6, 2));
  StreamState state(pipeline);
  const auto out = run_stream(pipeline, state, masked_imu(15));
  ASSERT_EQ(out.size(), 15u);
  for (size_t i = 0; i < out.size(); ++i) EXPECT_EQ(out[i].frame_index, static_cast<int64_t>(i));
  const auto stacked = stack_outputs(out);
  EXPECT_EQ(stacked.pose_local.sizes(), (at::IntArrayRef{15, 24, 3, 3}));
  EXPECT_EQ(stacked.tran.sizes(), (at::IntArrayRef{15, 3}));
}

TEST(Streaming, OutputDependsOnlyOnInputsUpToLatencyFramesAhead) {
  const auto model = seeded_model();
  const StreamingPipeline pipeline(model, -0.9, small_window(6, 2));
  const auto imu = masked_imu(16);
  auto changed = imu.clone();
  const int64_t m = 10;
  changed[m] += 1.0;
  StreamState a(pipeline), b(pipeline);
  const auto x = run_stream(pipeline, a, imu), y = run_stream(pipeline, b, changed);
  for (int64_t k = 0; k < 16; ++k) {
    const double d = max_diff(x[k].joints, y[k].joints) + max_diff(x[k].tran, y[k].tran);
    if (k + 2 < m) {
      EXPECT_EQ(d, 0.0) << "frame " << k << " saw frame " << m;  // k + F < m
    } else {
      EXPECT_GT(d, 0.0) << "frame " << k;  // frame m is inside its window (or in its past)
    }
  }
}

TEST(Streaming, ResetMakesTheSameInputGiveTheSameOutput) {
  const auto model = seeded_model();
  const StreamingPipeline pipeline(model, -0.9, small_window(6, 2));
  const auto imu = masked_imu(12);
  StreamState state(pipeline);
  const auto first = run_stream(pipeline, state, imu);
  state.reset();
  const auto second = run_stream(pipeline, state, imu);
  ASSERT_EQ(first.size(), second.size());
  for (size_t i = 0; i < first.size(); ++i) {
    EXPECT_TRUE(at::equal(first[i].joints, second[i].joints));
    EXPECT_TRUE(at::equal(first[i].tran, second[i].tran));  // translation and velocity cleared
  }
  // The first emitted frame uses v_c = g, not feet from before the reset (D4).
  StreamState fresh(pipeline);
  EXPECT_TRUE(at::equal(run_stream(pipeline, fresh, imu)[0].tran, second[0].tran));
}

TEST(Streaming, RefinedTranslationIsTheOnlineFusionOfTheRefinedJoints) {
  const auto model = seeded_model();
  const auto body = body::BodyModel::builtin();
  physics::OptimizerOptions physics_options;
  physics_options.physics_translation = physics::TranslationSource::kRefined;
  const auto optimizer = make_physics_optimizer(*body, physics_options);
  auto options = small_window(6, 2);
  options.physics.optimizer = optimizer.get();
  const StreamingPipeline pipeline(model, -0.9, options);
  StreamState state(pipeline);
  const auto out = run_stream(pipeline, state, masked_imu(15));
  // §8: the same online fusion, fed the refined joints the pipeline emits.
  OnlineTranslationState fusion;
  for (size_t i = 0; i < out.size(); ++i) {
    const auto joints = out[i].joints.contiguous();
    const auto logits = out[i].contact_logits.contiguous();
    const auto velocity = out[i].root_velocity.contiguous();
    const auto root =
        online_translation_step(options.translation, -0.9, fusion, joints.data_ptr<float>(),
                                logits.data_ptr<float>(), velocity.data_ptr<float>());
    for (int k = 0; k < 3; ++k) {
      EXPECT_FLOAT_EQ(out[i].tran[k].item<float>(), static_cast<float>(root[k])) << "frame " << i;
    }
  }
}

TEST(Streaming, PhysicsLagSmootherEmitsLaterAndSeesThatFarAhead) {
  // physics.online_lag_frames = 3 (default): the output comes 3 frames after the window's, and
  // the backward pass over those frames lets frame k depend on inputs up to k + 2 + 3.
  const auto model = seeded_model();
  const auto body = body::BodyModel::builtin();
  const auto smoother = make_physics_optimizer(*body, physics::OptimizerOptions());
  physics::OptimizerOptions causal_options;
  causal_options.online_lag_frames = 0;
  const auto causal = make_physics_optimizer(*body, causal_options);
  auto options = small_window(6, 2);
  options.physics.optimizer = smoother.get();
  const StreamingPipeline pipeline(model, -0.9, options);
  EXPECT_EQ(pipeline.physics_lag_frames(), 3);
  EXPECT_EQ(pipeline.latency_frames(), 5);
  EXPECT_EQ(pipeline.warmup_calls(), 5);
  const auto imu = masked_imu(16);
  {
    StreamState state(pipeline);
    for (int64_t k = 0; k < 5; ++k) EXPECT_FALSE(step(pipeline, state, imu[k]).has_value());
    const auto first = step(pipeline, state, imu[5]);
    ASSERT_TRUE(first.has_value());
    EXPECT_EQ(first->frame_index, 0);
  }
  auto changed = imu.clone();
  const int64_t m = 10;
  changed[m] += 1.0;
  StreamState a(pipeline), b(pipeline);
  const auto x = run_stream(pipeline, a, imu), y = run_stream(pipeline, b, changed);
  ASSERT_EQ(x.size(), 16u);
  for (int64_t k = 0; k < 16; ++k) {
    EXPECT_EQ(x[k].frame_index, k);
    const double d = max_diff(x[k].pose_local, y[k].pose_local) + max_diff(x[k].tran, y[k].tran);
    if (k + 5 < m) {
      EXPECT_EQ(d, 0.0) << "frame " << k << " saw frame " << m;
    } else {
      EXPECT_GT(d, 0.0) << "frame " << k;
    }
  }
  // Without the lag the same frames come out causal: other poses, the window's latency.
  options.physics.optimizer = causal.get();
  const StreamingPipeline causal_pipeline(model, -0.9, options);
  EXPECT_EQ(causal_pipeline.latency_frames(), 2);
  StreamState c(causal_pipeline);
  const auto z = run_stream(causal_pipeline, c, imu);
  EXPECT_GT(max_diff(z[8].pose_local, x[8].pose_local), 1e-6);
  // compat emits every call, which a lag cannot.
  options.physics.optimizer = smoother.get();
  options.compat = true;
  EXPECT_THROW(StreamingPipeline(model, -0.9, options), Error);
}

TEST(Streaming, CompatEmitsEveryCallAndMatchesItsFullForward) {
  const auto model = seeded_model();
  auto options = small_window(6, 3);  // compat window = past + future = 9, output at 6
  options.compat = true;
  const StreamingPipeline fast(model, -0.9, options);
  options.optimized = false;
  const StreamingPipeline slow(model, -0.9, options);
  EXPECT_EQ(fast.window_frames(), 9);
  const auto imu = masked_imu(14);
  StreamState a(fast), b(slow);
  for (int64_t k = 0; k < 14; ++k) {
    const auto x = step(fast, a, imu[k]), y = step(slow, b, imu[k]);
    ASSERT_TRUE(x.has_value()) << "call " << k;
    ASSERT_TRUE(y.has_value());
    EXPECT_EQ(x->frame_index, std::max<int64_t>(0, k - 2));
    expect_close(*x, *y, 1e-5);
  }
}

TEST(Streaming, CompatRunStreamDropsTheFirstOutputsLikeTheOriginal) {
  const auto model = seeded_model();
  auto options = small_window(6, 3);
  options.compat = true;
  const StreamingPipeline pipeline(model, -0.9, options);
  StreamState state(pipeline);
  const auto out = run_stream(pipeline, state, masked_imu(10));
  ASSERT_EQ(out.size(), 10u);
  // Pad 3, drop 3: output i comes from call i + 3 = window position of frame i + 1 (D3 shift).
  EXPECT_EQ(out[0].frame_index, 1);
  EXPECT_EQ(out[8].frame_index, 9);
}

TEST(Streaming, CompatResetKeepsTheVelocityState) {
  const auto model = seeded_model();
  auto options = small_window(6, 3);
  options.compat = true;
  const StreamingPipeline pipeline(model, -0.9, options);
  const auto imu = masked_imu(10);
  StreamState state(pipeline);
  const auto first = run_stream(pipeline, state, imu);
  state.reset();
  const auto second = run_stream(pipeline, state, imu);
  // Same window contents (pose identical) but the Velocity LSTM continued (D1): translation
  // differs.
  EXPECT_TRUE(at::allclose(first[5].joints, second[5].joints));
  EXPECT_GT(max_diff(first[5].tran, second[5].tran), 0.0);
}

// ---- low latency: a reference with ATen ops (forward directions carried, reverse from zero) ----

struct Cell {
  at::Tensor h, c;
};

Cell lstm_cell(const at::Tensor& x, const torch::nn::LSTM& lstm, const std::string& suffix,
               const Cell* state) {
  const auto p = lstm->named_parameters();
  auto gates = p["weight_ih" + suffix].mv(x) + p["bias_ih" + suffix] + p["bias_hh" + suffix];
  if (state) gates = gates + p["weight_hh" + suffix].mv(state->h);
  const auto g = gates.chunk(4);
  auto c = at::sigmoid(g[0]) * at::tanh(g[2]);
  if (state) c = c + at::sigmoid(g[1]) * state->c;
  return {at::sigmoid(g[3]) * at::tanh(c), c};
}

at::Tensor reference_step(const models::Rnn& rnn, const at::Tensor& x, std::vector<Cell>& state,
                          bool first) {
  auto y = at::relu(at::linear(x, rnn->linear1->weight, rnn->linear1->bias));
  const bool bi = rnn->options().bidirectional;
  for (int layer = 0; layer < 2; ++layer) {
    const std::string l = "_l" + std::to_string(layer);
    const auto forward = lstm_cell(y, rnn->rnn, l, first ? nullptr : &state[layer]);
    state[layer] = forward;
    y = bi ? at::cat({forward.h, lstm_cell(y, rnn->rnn, l + "_reverse", nullptr).h}, 0) : forward.h;
  }
  return at::linear(y, rnn->linear2->weight, rnn->linear2->bias);
}

void expect_low_latency_matches_reference_steps(const LoadedModel& model) {
  c10::NoGradGuard no_grad;
  StreamingOptions options;
  options.low_latency = true;
  const StreamingPipeline pipeline(model, -0.9, options);
  StreamState state(pipeline);
  const auto imu = masked_imu(6);
  std::vector<std::vector<Cell>> ref(4, std::vector<Cell>(2));
  OnlineTranslationState translation;
  for (int64_t t = 0; t < 6; ++t) {
    const auto out = step(pipeline, state, imu[t]);
    ASSERT_TRUE(out.has_value());  // no warm-up, latency 0
    EXPECT_EQ(out->frame_index, t);
    const auto& net = *model.net;
    const auto joints = reference_step(net.joints->joints, imu[t], ref[0], t == 0);
    const auto unit = at::cat({joints, imu[t]});
    const auto r6d = reference_step(net.pose->pose, unit, ref[1], t == 0);
    const auto contact = reference_step(net.foot_contact->footcontact, unit, ref[2], t == 0);
    const auto velocity = reference_step(net.velocity->vel, unit, ref[3], t == 0).contiguous();
    EXPECT_LT(max_diff(out->joints.reshape({72}), joints), 1e-5);
    EXPECT_LT(max_diff(out->pose_local, models::post_process_pose(r6d)), 1e-5);
    EXPECT_LT(max_diff(out->contact_logits, contact), 1e-5);
    const auto j = joints.contiguous();
    const auto c = contact.contiguous();
    const auto root = online_translation_step({}, -0.9, translation, j.data_ptr<float>(),
                                              c.data_ptr<float>(), velocity.data_ptr<float>());
    EXPECT_NEAR(out->tran[0].item<double>(), root[0], 1e-5);
    EXPECT_NEAR(out->tran[2].item<double>(), root[2], 1e-5);
  }
  // Causal with latency 0: the first frame equals the offline forward of that frame alone.
  state.reset();
  const auto first = step(pipeline, state, imu[0]);
  const auto offline = model.net->forward(imu.narrow(0, 0, 1).unsqueeze(0));
  EXPECT_LT(max_diff(first->joints.reshape({72}), offline.joints[0][0]), 1e-5);
}

TEST(Streaming, LowLatencyCarriesForwardStatesAndRestartsReverseDirections) {
  expect_low_latency_matches_reference_steps(seeded_model());
}

TEST(Streaming, LowLatencyHandlesModulesOfDifferentHiddenSizes) {
  expect_low_latency_matches_reference_steps(seeded_model(7, mp::testing::distinct_hidden_sizes()));
}

TEST(Streaming, RejectsAFrameOfTheWrongSize) {
  const auto model = seeded_model();
  const StreamingPipeline pipeline(model, -0.9, {});
  StreamState state(pipeline);
  EXPECT_THROW(step(pipeline, state, at::zeros({59})), Error);
}

}  // namespace
}  // namespace mp::infer
