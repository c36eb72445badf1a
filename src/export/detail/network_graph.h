// Pieces of the MobilePoser graph that the tests pin on their own: the LSTM gate-order conversion
// and one recurrent block as a standalone model (onnx_model.cpp builds both).
#pragma once

#include <ATen/core/Tensor.h>

#include <string>

#include "models/rnn.h"

namespace mp::exporting::detail {

// LibTorch's LSTM gate blocks i, f, g, o (rows of [4H, ...] or [4H]) -> ONNX's i, o, f, c.
at::Tensor to_onnx_gate_order(const at::Tensor& w);

// One block (Linear1 → ReLU → 2-layer LSTM → Linear2) as a checked model: input "x" [T,1,n_in]
// -> output "y" [T,1,n_out] (layout of the full graph, batch 1), float32 weights.
std::string rnn_block_model(const models::Rnn& rnn, int opset);

}  // namespace mp::exporting::detail
