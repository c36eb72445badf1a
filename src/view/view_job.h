// `mobileposer view`: a dataset file + the prediction npz `infer` wrote for it -> the viewer folder
// (viewer.h), after checking that the two files describe the same sequences.
#pragma once

#include <cstdint>
#include <string>

#include "view/viewer.h"

namespace mp::view {

struct ViewOptions {
  std::string data;       // dataset .h5 (the ground truth)
  std::string pred;       // prediction .npz written by `mobileposer infer` for that dataset
  std::string out;        // output folder (created; replaced if it is an earlier viewer folder)
  int64_t sequence = -1;  // dataset sequence index to show; -1 = every sequence
  // SMPL-layout body model .npz: its skeleton for FK and its mesh in the page; "" = the built-in
  // body, skeleton only.
  std::string body_model;
  // Device combo of the prediction ("lw_rp"); "" = the npz's `combo` (infer writes it), else none.
  std::string combo;
  std::string web_dir;    // the page sources and three.js (viewer.h); the CLI finds web/
  void validate() const;  // kBadInput "view: <field> ...: <rule>"
};

struct ViewSummary {
  ViewerSummary viewer;
  std::string combo;  // the combo marked on the bodies ("" = none)
};

// kBadInput, before anything is written, naming both files: a prediction whose sequence count or
// per-sequence length differs from the dataset's, a --sequence index the dataset lacks, missing
// npz keys or bad shapes.
ViewSummary run_view(const ViewOptions& options);

}  // namespace mp::view
