// `.pt` import and export (docs/pt-datasets.md).
#include "data/import_pt.h"

#include <ATen/ATen.h>

#include "body/body_model.h"
#include "body/lbs.h"
#include "core/error.h"
#include "core/tensor_check.h"
#include "data/open_dataset.h"
#include "data/sensor_set.h"
#include "data/synthesis.h"
#include "io/pt_dataset.h"

namespace mp::data {

ImportSummary import_pt(const PtImportOptions& options) {
  ImportRun run("pt");
  MP_CHECK_INPUT(!options.out.empty(), "import pt: --out FILE.h5 is required");
  const CompletedPtDataset dataset =
      read_completed_pt(options.source_file, {options.layout, options.body_model});
  run.summary.files = 1;
  run.summary.notes.push_back(options.source_file + ": " + dataset.pt.description());
  for (const auto& note : dataset.notes) run.summary.notes.push_back(note);
  auto& writers =
      run.open_outputs(options.source_file, dataset.pt.attributes, {{"all", options.out}});
  writers.count_file("all");
  for (const auto& record : dataset.pt.sequences) writers.append("all", record);
  return run.finish();
}

namespace {

std::string describe(const at::Tensor& t) {
  std::string dims = "[N";
  for (int64_t d = 1; d < t.dim(); ++d) dims += "," + std::to_string(t.size(d));
  if (t.dim() == 1) dims = "[" + std::to_string(t.size(0));
  // Python's names, as torch.load users see them.
  const at::ScalarType type = t.scalar_type();
  return dims + "] " +
         (type == at::kFloat ? "float32"
          : type == at::kInt ? "int32"
                             : std::string(c10::toString(type)));
}

}  // namespace

PtExportSummary export_pt(const PtExportOptions& options) {
  MP_CHECK_INPUT(!options.out.empty(), "export-data: --out FILE.pt is required");
  const io::DatasetReader reader = open_dataset(options.dataset);
  const auto& attributes = reader.attributes();
  std::string record = options.record;
  if (record.empty()) record = attributes.source == "synthetic" ? "amass" : attributes.source;
  MP_CHECK_INPUT(
      record == "amass" || record == "dip" || record == "totalcapture" || record == "imuposer",
      "export-data: --record " + record + ": expected amass, dip, totalcapture or imuposer");
  MP_CHECK_INPUT(reader.num_sequences() > 0, options.dataset + ": no sequences");
  const bool six = record != "imuposer", with_joint = record == "amass" || record == "dip";
  const auto model = body::BodyModel::load(options.body_model);
  const std::vector<int64_t> pelvis_site = {
      model->sensor_vertex(sensor_set("mobileposer").sites[kNumSlots])};

  io::TensorLists lists;
  const auto add = [&](const std::string& key) -> std::vector<at::Tensor>& {
    for (auto& [name, list] : lists) {
      if (name == key) return list;
    }
    lists.emplace_back(key, std::vector<at::Tensor>());
    return lists.back().second;
  };
  // The original's key order (process.py).
  if (with_joint) {
    add("joint");
    add("pose");
    add("shape");
    add("tran");
  }
  add("acc");
  add("ori");
  add("pose");
  add("tran");
  if (record == "amass") add("contact");

  PtExportSummary summary;
  summary.path = options.out;
  summary.record = record;
  for (int64_t s = 0; s < reader.num_sequences(); ++s) {
    const auto r = reader.read_sequence(s);
    io::require_finite(r, options.dataset, s, {"acc", "ori", "pose", "tran"});
    const int64_t n = r.frames();
    at::Tensor acc = r.acc, ori = r.ori;
    at::Tensor joint;
    if (six || with_joint) {
      const auto posed = body::pose_body(*model, r.pose, r.shape, r.tran, pelvis_site);
      joint = posed.kinematics.joints.to(at::kFloat).contiguous();
      if (six) {
        const auto pelvis_acc =
            synthesize_acceleration(posed.vertices.to(at::kDouble), attributes.fps).to(at::kFloat);
        const auto pelvis_ori =
            posed.kinematics.global_rot.select(1, 0).unsqueeze(1).to(at::kFloat);
        acc = at::cat({acc, pelvis_acc}, 1);
        ori = at::cat({ori, pelvis_ori}, 1);
      }
    }
    add("acc").push_back(acc.contiguous());
    add("ori").push_back(ori.contiguous());
    add("pose").push_back(r.pose.contiguous());
    add("tran").push_back(r.tran.contiguous());
    if (with_joint) {
      add("joint").push_back(joint);
      add("shape").push_back(r.shape.reshape({body::kNumBetas}).contiguous());
    }
    if (record == "amass") add("contact").push_back(r.contact.to(at::kInt).contiguous());
    summary.frames += n;
  }
  summary.sequences = reader.num_sequences();
  for (const auto& [key, list] : lists) summary.keys.push_back(key + " " + describe(list.front()));
  io::save_tensor_lists(options.out, lists);
  if (six) {
    summary.notes.push_back(
        "sensor 5 (pelvis), which the method never reads, is synthesized: orientation = root "
        "rotation, acceleration from the pelvis site (docs/method.md §2.7)");
  }
  if (with_joint) {
    summary.notes.push_back(
        "joint: forward kinematics with each sequence's shape and "
        "translation, as process.py stores it");
  }
  char fps[32];
  std::snprintf(fps, sizeof(fps), "%g", attributes.fps);
  summary.notes.push_back(std::string("frames at ") + fps +
                          " fps as stored (the original assumes 30 fps, 60 for totalcapture)");
  return summary;
}

}  // namespace mp::data
