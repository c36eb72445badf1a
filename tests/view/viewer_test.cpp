// The viewer folder writer: files, data header and float32 payload, alignment of the predicted
// path, per-frame errors, the atomic folder replace, and bad input.
#include "view/viewer.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "body/body_model.h"
#include "body/forward_kinematics.h"
#include "core/error.h"
#include "core/json.h"
#include "view/view_fixtures.h"

namespace mp::view {
namespace {

namespace fs = std::filesystem;
using json = core::Json;

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<uint8_t> unbase64(const std::string& text) {
  std::vector<uint8_t> out;
  uint32_t buffer = 0;
  int bits = 0;
  for (const char c : text) {
    int v;
    if (c >= 'A' && c <= 'Z')
      v = c - 'A';
    else if (c >= 'a' && c <= 'z')
      v = c - 'a' + 26;
    else if (c >= '0' && c <= '9')
      v = c - '0' + 52;
    else if (c == '+')
      v = 62;
    else if (c == '/')
      v = 63;
    else
      continue;  // '=' padding
    buffer = (buffer << 6) | static_cast<uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<uint8_t>((buffer >> bits) & 0xff));
    }
  }
  return out;
}

// window.mobileposerViewerData("<id>", {header}, "<base64>");
struct DataScript {
  std::string id;
  json header;
  std::vector<uint8_t> bytes;
  at::Tensor array(const std::string& name) const {
    const auto& a = header["arrays"][name];
    std::vector<int64_t> shape = a["shape"].get<std::vector<int64_t>>();
    int64_t count = 1;
    for (const auto d : shape) count *= d;
    auto t = at::empty(shape, at::kFloat);
    std::memcpy(t.data_ptr<float>(), bytes.data() + a["offset"].get<size_t>(), count * 4);
    return t;
  }
};
DataScript parse_data_script(const std::string& text) {
  const std::string prefix = "window.mobileposerViewerData(";
  EXPECT_EQ(text.rfind(prefix, 0), 0u);
  const size_t payload = text.rfind(",\n\"");
  const std::string args = "[" + text.substr(prefix.size(), payload - prefix.size()) + "]";
  const auto parsed = core::parse_json(args, "data script");
  DataScript d;
  d.id = parsed[0].get<std::string>();
  d.header = parsed[1];
  const size_t end = text.rfind("\");");
  d.bytes = unbase64(text.substr(payload + 3, end - payload - 3));
  return d;
}

class ViewerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = ::testing::TempDir() + "/viewer_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    options_.web_dir = testing::make_fake_web(dir_ + "/web");
    options_.fps = 30;
  }
  std::string dir_;
  ViewerOptions options_;
};

TEST_F(ViewerTest, WritesPageScriptsAndFloat32Data) {
  const auto model = body::BodyModel::builtin();
  const std::vector<ViewerItem> items = {testing::random_item(10, 1), testing::random_item(6, 2)};
  const auto summary = write_viewer(items, *model, options_, dir_ + "/view");
  EXPECT_EQ(summary.items, 2);
  EXPECT_EQ(summary.frames, 16);
  EXPECT_GT(summary.bytes, 10 * 24 * 3 * 4);
  for (const char* f :
       {"index.html", "viewer.js", "three.js", "data/index.js", "data/item_0.js", "data/item_1.js"})
    EXPECT_TRUE(fs::is_regular_file(dir_ + "/view/" + f)) << f;
  EXPECT_FALSE(fs::exists(dir_ + "/view/data/mesh.js"));  // no mesh asked for
  EXPECT_FALSE(fs::exists(dir_ + "/view.tmp"));
  EXPECT_NE(read(dir_ + "/view/three.js").find("window.THREE = Object.freeze("), std::string::npos);

  const std::string index = read(dir_ + "/view/data/index.js");
  const std::string prefix = "window.mobileposerViewerIndex = ";
  ASSERT_EQ(index.rfind(prefix, 0), 0u);
  const auto j =
      core::parse_json(index.substr(prefix.size(), index.rfind(';') - prefix.size()), "index.js");
  EXPECT_EQ(j["joints"], 24);
  EXPECT_EQ(j["items"].size(), 2u);
  EXPECT_EQ(j["items"][1]["frames"], 6);
  EXPECT_EQ(j["items"][1]["file"], "data/item_1.js");
  EXPECT_EQ(j["parents"][4], 1);  // left knee -> left hip

  const auto d = parse_data_script(read(dir_ + "/view/data/item_0.js"));
  EXPECT_EQ(d.id, "item_0");
  EXPECT_EQ(d.header["frames"], 10);
  EXPECT_EQ(d.header["combo"], "lw_rp");
  EXPECT_EQ(d.header["slots"], json::array({0, 3}));
  EXPECT_EQ(d.header["metrics"]["mpjpe_cm"], 12.5);
  EXPECT_TRUE(d.header["metrics"]["jitter"].is_null());  // JSON has no NaN
  EXPECT_EQ(d.header["byte_length"].get<size_t>(), d.bytes.size());
  // joints_true = FK of the true pose with its translation.
  const auto rest = body::rest_shape(*model, at::Tensor()).joints;
  const auto fk = body::forward_kinematics(items[0].pose_true, rest, items[0].tran_true);
  EXPECT_TRUE(at::allclose(d.array("joints_true"), fk.joints, 1e-5, 1e-5));
  // The predicted root starts where the true one does and moves at the predicted speed.
  const auto jp = d.array("joints_pred");
  EXPECT_TRUE(at::allclose(jp[0][0], fk.joints[0][0], 1e-5, 1e-5));
  const auto step = (jp[9][0] - jp[0][0]) - (items[0].tran_pred[9] - items[0].tran_pred[0]);
  EXPECT_LT(step.abs().max().item<float>(), 1e-5);
  EXPECT_EQ(d.array("sensors_true").sizes(), (at::IntArrayRef{10, 5, 3}));
  EXPECT_TRUE(at::allclose(d.array("contact_pred"), items[0].contact_pred));
  // The floor lies below every true joint.
  EXPECT_LT(d.header["floor_y"].get<double>(), fk.joints.select(2, 1).min().item<double>());
}

TEST_F(ViewerTest, FrameErrorsAreZeroForThePoseItselfAndMeasureDrift) {
  const auto model = body::BodyModel::builtin();
  auto item = testing::random_item(5, 3);
  item.pose_pred = item.pose_true;
  item.tran_pred = item.tran_true + 7.0;  // a constant offset is not an error
  auto e = frame_errors(*model, item);
  EXPECT_LT(e.joint_position_cm.abs().max().item<float>(), 1e-4);
  EXPECT_LT(e.translation_cm.abs().max().item<float>(), 1e-4);
  // 1 cm more per frame along z: the error at frame t is t cm.
  item.tran_pred.select(1, 2).add_(at::arange(5, at::kFloat) * 0.01f);
  e = frame_errors(*model, item);
  EXPECT_TRUE(at::allclose(e.translation_cm, at::arange(5, at::kFloat), 1e-4, 1e-4));
}

TEST_F(ViewerTest, ReplacesAnEarlierViewerButNoOtherFolder) {
  const auto model = body::BodyModel::builtin();
  const std::vector<ViewerItem> items = {testing::random_item(4, 1)};
  write_viewer(items, *model, options_, dir_ + "/view");
  const auto again = write_viewer({testing::random_item(7, 2)}, *model, options_, dir_ + "/view");
  EXPECT_EQ(again.frames, 7);
  fs::create_directories(dir_ + "/mine");
  testing::write_text(dir_ + "/mine/notes.txt", "keep");
  EXPECT_THROW(write_viewer(items, *model, options_, dir_ + "/mine"), Error);
  EXPECT_EQ(read(dir_ + "/mine/notes.txt"), "keep");
  EXPECT_FALSE(fs::exists(dir_ + "/mine.tmp"));
}

TEST_F(ViewerTest, RejectsMismatchedArraysBeforeWritingAnything) {
  const auto model = body::BodyModel::builtin();
  auto item = testing::random_item(6, 1);
  item.pose_pred = item.pose_pred.narrow(0, 0, 5);
  try {
    write_viewer({item}, *model, options_, dir_ + "/view");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::kBadInput);
    EXPECT_NE(std::string(e.what()).find("seq1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("predicted pose"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir_ + "/view"));
  EXPECT_FALSE(fs::exists(dir_ + "/view.tmp"));
}

TEST_F(ViewerTest, WritesTheMeshOnceWhenAsked) {
  const auto model = body::BodyModel::builtin();
  options_.mesh = true;
  write_viewer({testing::random_item(3, 1)}, *model, options_, dir_ + "/view");
  const auto mesh = parse_data_script(read(dir_ + "/view/data/mesh.js"));
  EXPECT_EQ(mesh.header["vertices"], model->num_vertices());
  const auto faces = mesh.array("faces");
  EXPECT_EQ(faces.size(0), model->faces().size(0));
  EXPECT_EQ(faces.max().item<float>(), static_cast<float>(model->faces().max().item<int64_t>()));
  const auto weights = mesh.array("skin_weight");
  EXPECT_TRUE(at::allclose(weights.sum(1), at::ones({weights.size(0)}), 1e-5, 1e-5));
  const auto item = parse_data_script(read(dir_ + "/view/data/item_0.js"));
  EXPECT_EQ(item.array("rotations_pred").sizes(), (at::IntArrayRef{3, 24, 3, 3}));
}

TEST(CheckWebAssets, NamesTheMissingFileAndHowToGetIt) {
  const std::string dir = ::testing::TempDir() + "/web_assets_missing";
  fs::remove_all(dir);
  testing::write_text(dir + "/viewer/index.html", "x");
  testing::write_text(dir + "/viewer/viewer.js", "x");
  try {
    check_web_assets(dir);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::kBadInput);
    const std::string message = e.what();
    EXPECT_NE(message.find("node_modules/three/build/three.core.js: missing"), std::string::npos)
        << message;
    EXPECT_NE(message.find("npm ci"), std::string::npos) << message;
  }
}

}  // namespace
}  // namespace mp::view
