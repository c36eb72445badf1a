// The browser viewer's output folder: index.html, the page script, three.js joined into one
// classic script, and per-item data files (float32 arrays in base64 behind a small JSON header,
// loaded by <script> tags so the page works from file:// and any static server). What goes into
// an item comes from view_job.h (dataset + pred.npz) or html_report.h (eval's worst items).
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace mp::body {
class BodyModel;
}
namespace mp::core {
class Progress;
}

namespace mp::view {

// One ground-truth / prediction pair shown by the viewer (one sequence under one device combo).
struct ViewerItem {
  std::string label;                // shown in the item list ("walk_01.npz (lw_rp)")
  std::string sequence_name;        // the dataset's name of the sequence
  int64_t sequence = 0;             // its index in the dataset
  std::string combo;                // device combo name ("lw_rp"); "" = unknown (no slots marked)
  at::Tensor pose_true, pose_pred;  // [T,24,3,3] local rotations (joint 0 = global root)
  at::Tensor tran_true, tran_pred;  // [T,3] m, world y up
  at::Tensor contact_true;          // [T,2] foot contact labels (left, right) 0/1; undefined = none
  at::Tensor contact_pred;          // [T,2] predicted contact probabilities; undefined = none
  // Scalar metrics shown beside the item (key -> value, units in the key); may be empty.
  std::map<std::string, double> metrics;
};

struct ViewerOptions {
  // Folder with the page sources (index.html, viewer.js) and node_modules/three (web/ of the
  // source tree, after `npm ci`). Required.
  std::string web_dir;
  // Draw the skinned mesh as well as the skeleton (the body model's faces and weights go into
  // data/mesh.js). The skeleton, sensor sites and errors are drawn either way.
  bool mesh = false;
  // Frame rate of the items, Hz (playback speed, time axis). > 0.
  double fps = 30;
  // Sensor set whose body sites mark the device slots (data/sensor_set.h): the dataset's.
  std::string sensor_set = "mobileposer";
  // Page title (dataset and weights, for instance).
  std::string title = "MobilePoser viewer";
  void validate() const;  // kBadInput "view: <field> = <value>: <rule>"
};

struct ViewerSummary {
  std::string out;     // the folder written
  int64_t items = 0;   // data files
  int64_t frames = 0;  // over all items
  int64_t bytes = 0;   // of the whole folder
};

// Per-frame errors of one item, as drawn by the page's curves.
struct FrameErrors {
  // [T] cm: mean over the 24 joints of ‖(p_j − p_root) − (g_j − g_root)‖, FK of the poses with the
  // ignored joints reset (so its mean is the item's MPJPE, eval/metrics.h).
  at::Tensor joint_position_cm;
  // [T] cm: ‖(tran_p[t] − tran_p[0]) − (tran_t[t] − tran_t[0])‖, the drift since the first frame.
  at::Tensor translation_cm;
};
FrameErrors frame_errors(const body::BodyModel& model, const ViewerItem& item);

// Where the page sources are: `web_dir`/viewer/{index.html,viewer.js} and
// `web_dir`/node_modules/three/build/{three.core.js,three.module.js}. kBadInput naming the missing
// file and saying how to get it (`cd web && npm ci`).
void check_web_assets(const std::string& web_dir);

// Writes the viewer folder `out_dir` (replaced if it exists): built in `<out_dir>.tmp` and renamed
// when complete, so an error leaves no folder. kBadInput for items whose arrays disagree in shape
// (naming the item) and for an unwritable destination.
ViewerSummary write_viewer(const std::vector<ViewerItem>& items, const body::BodyModel& model,
                           const ViewerOptions& options, const std::string& out_dir,
                           core::Progress* progress = nullptr);

}  // namespace mp::view
