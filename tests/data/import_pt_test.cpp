// import_pt / export_pt: a .pt dataset converts to HDF5 and back into the original's record with
// its keys, shapes and dtypes (docs/pt-datasets.md).
#include "data/import_pt.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/rotations.h"
#include "io/dataset_file.h"
#include "io/pt_dataset.h"
#include "support/files.h"

namespace mp::data {
namespace {

std::string write_dip_like_h5(const std::string& path) {
  io::DatasetAttributes attributes;
  attributes.source = "dip";
  attributes.has_translation = false;
  io::DatasetWriter writer(path, attributes);
  at::manual_seed(2);
  for (int64_t n : {12, 9}) {
    io::SequenceRecord r;
    r.name = "s_09/" + std::to_string(n) + ".pkl";
    r.acc = at::randn({n, 5, 3});
    r.ori = core::axis_angle_to_matrix(at::randn({n, 5, 3}));
    r.pose = core::axis_angle_to_matrix(at::randn({n, 24, 3}) * 0.2);
    r.tran = at::zeros({n, 3});
    r.joints = at::zeros({n, 24, 3});
    r.contact = at::zeros({n, 2}, at::kByte);
    r.present = at::ones({n, 5}, at::kByte);
    r.shape = at::ones({10});
    writer.append(r);
  }
  writer.close();
  return path;
}

TEST(ExportPt, WritesTheOriginalsDipRecordThatImportsBack) {
  const std::string dir = mp::testing::fresh_test_dir("import_pt");
  const auto h5 = write_dip_like_h5(dir + "/dip.h5");
  const auto summary = export_pt({h5, dir + "/dip_test.pt", "", ""});
  EXPECT_EQ(summary.record, "dip");
  EXPECT_EQ(summary.keys,
            (std::vector<std::string>{"joint [N,24,3] float32", "pose [N,24,3,3] float32",
                                      "shape [10] float32", "tran [N,3] float32",
                                      "acc [N,6,3] float32", "ori [N,6,3,3] float32"}));
  EXPECT_EQ(summary.frames, 21);
  const auto lists = io::load_tensor_lists(dir + "/dip_test.pt");
  EXPECT_EQ(lists[0].second[0].sizes(), (std::vector<int64_t>{12, 24, 3}));

  PtImportOptions options;
  options.source_file = dir + "/dip_test.pt";
  options.out = dir + "/back.h5";
  options.layout = "mobileposer";
  const auto imported = import_pt(options);
  ASSERT_EQ(imported.outputs.size(), 1u);
  EXPECT_EQ(imported.outputs[0].sequences, 2);
  EXPECT_EQ(imported.outputs[0].frames, 21);
  const io::DatasetReader original(h5), back(dir + "/back.h5");
  EXPECT_EQ(back.attributes().source, "dip");
  EXPECT_FALSE(back.attributes().has_translation);
  EXPECT_EQ(back.names(), (std::vector<std::string>{"dip_test.pt#0", "dip_test.pt#1"}));
  for (const char* field : {"acc", "ori", "pose", "tran"}) {
    EXPECT_TRUE(at::equal(back.read_frames(field, 0, 21), original.read_frames(field, 0, 21)))
        << field;
  }
  EXPECT_TRUE(at::equal(back.shapes(), original.shapes()));

  EXPECT_THROW(export_pt({h5, dir + "/x.pt", "", "walking"}), mp::Error);
  EXPECT_FALSE(std::filesystem::exists(dir + "/x.pt"));
}

}  // namespace
}  // namespace mp::data
