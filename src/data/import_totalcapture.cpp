// TotalCapture import (docs/method.md §3.2, D10; docs/formats.md §4).
#include "data/import_totalcapture.h"

#include <ATen/ATen.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <regex>
#include <sstream>

#include "body/forward_kinematics.h"
#include "body/lbs.h"
#include "core/constants.h"
#include "core/error.h"
#include "core/log.h"
#include "core/rotations.h"
#include "core/tensor_check.h"
#include "data/sensor_set.h"
#include "data/synthesis.h"

namespace mp::data {
namespace fs = std::filesystem;

namespace {

constexpr double kPlacementLimitRad = 25.0 * core::kPi / 180.0;
constexpr double kRadToDeg = 180.0 / core::kPi;
// Candidate bones of the placement check (D10): forearms, thighs, lower legs, head, pelvis.
constexpr std::array<int, 8> kCandidateBones = {18, 19, 1, 2, 4, 5, 15, 0};

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::vector<std::string> split_tabs(const std::string& line) {
  std::vector<std::string> fields;
  size_t start = 0;
  for (;;) {
    const auto tab = line.find('\t', start);
    fields.push_back(
        line.substr(start, tab == std::string::npos ? std::string::npos : tab - start));
    if (tab == std::string::npos) break;
    start = tab + 1;
  }
  // Trailing TAB (and stray whitespace) give empty last fields.
  while (!fields.empty() && fields.back().find_first_not_of(" \r") == std::string::npos)
    fields.pop_back();
  return fields;
}

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \r\n");
  if (a == std::string::npos) return "";
  const auto b = s.find_last_not_of(" \r\n");
  return s.substr(a, b - a + 1);
}

}  // namespace

void TotalCaptureImportOptions::validate() const {
  require_source_and_out("import totalcapture", source_dir,
                         "the DIP-format s<k>_<motion>.pkl files", out_prefix);
  std::array<int64_t, 6> sorted = sensor_order;
  std::sort(sorted.begin(), sorted.end());
  for (int i = 0; i < 6; ++i) {
    MP_CHECK_INPUT(sorted[i] == i,
                   "import totalcapture: --sensor-order must be a permutation of 0..5, found " +
                       std::to_string(sensor_order[0]) + "," + std::to_string(sensor_order[1]) +
                       "," + std::to_string(sensor_order[2]) + "," +
                       std::to_string(sensor_order[3]) + "," + std::to_string(sensor_order[4]) +
                       "," + std::to_string(sensor_order[5]));
  }
}

at::Tensor ViconPositions::joint(const std::string& name, const std::string& where) const {
  for (size_t i = 0; i < joints.size(); ++i) {
    if (joints[i] == name) return positions.select(1, static_cast<int64_t>(i));
  }
  std::string known;
  for (const auto& j : joints) known += (known.empty() ? "" : ", ") + j;
  throw Error::bad_input(where + ": joint '" + name + "' missing; found [" + known + "]");
}

ViconPositions parse_vicon_positions(const std::string& text, const std::string& where) {
  std::istringstream in(text);
  std::string line;
  ViconPositions out;
  int64_t line_number = 0;
  while (out.joints.empty() && std::getline(in, line)) {
    ++line_number;
    for (const auto& f : split_tabs(line)) {
      const auto name = trim(f);
      if (!name.empty()) out.joints.push_back(name);
    }
  }
  MP_CHECK_INPUT(!out.joints.empty(), where + ": no header line of joint names");
  const size_t num_joints = out.joints.size();
  std::vector<double> values;
  int64_t frames = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (trim(line).empty()) continue;
    const auto fields = split_tabs(line);
    MP_CHECK_INPUT(fields.size() == num_joints, where + ": line " + std::to_string(line_number) +
                                                    ": expected " + std::to_string(num_joints) +
                                                    " joints, found " +
                                                    std::to_string(fields.size()));
    for (const auto& field : fields) {
      const char* p = field.c_str();
      for (int k = 0; k < 3; ++k) {
        char* end = nullptr;
        const double v = std::strtod(p, &end);
        MP_CHECK_INPUT(end != p && std::isfinite(v),
                       where + ": line " + std::to_string(line_number) +
                           ": expected 3 numbers per joint, found '" + field + "'");
        values.push_back(v);
        p = end;
      }
      MP_CHECK_INPUT(trim(p).empty(), where + ": line " + std::to_string(line_number) +
                                          ": expected 3 numbers per joint, found '" + field + "'");
    }
    ++frames;
  }
  MP_CHECK_INPUT(frames > 0, where + ": no frames after the header");
  out.positions =
      at::tensor(values, at::kDouble).reshape({frames, static_cast<int64_t>(num_joints), 3});
  return out;
}

ViconPositions read_vicon_positions(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  MP_CHECK_INPUT(in, path + ": cannot read");
  std::stringstream s;
  s << in.rdbuf();
  return parse_vicon_positions(s.str(), path);
}

at::Tensor vicon_translation(const at::Tensor& spine_inches) {
  MP_CHECK_SHAPE(spine_inches, {-1, 3}, "Vicon Spine");
  // Vicon -> the IMU data's y-up frame: a 180° turn about y (negate x and z).
  const auto flip = at::tensor({-1.0, 1.0, -1.0}, spine_inches.options());
  const auto metres = spine_inches * kInchToMetre * flip;
  return metres - metres.narrow(0, 0, 1);
}

at::Tensor correct_acc_bias(const at::Tensor& acc_real, const at::Tensor& acc_synthetic) {
  MP_CHECK_SHAPE(acc_real, {-1, -1, 3}, "real acceleration");
  MP_CHECK_SHAPE(acc_synthetic, {acc_real.size(0), acc_real.size(1), 3}, "synthetic acceleration");
  return acc_real + (acc_synthetic.mean(0, true) - acc_real.mean(0, true));
}

bool PlacementCheck::ok() const {
  for (int i = 0; i < 6; ++i) {
    if (best_joint[i] != expected_joint[i] || expected_dispersion[i] > kPlacementLimitRad)
      return false;
  }
  return true;
}

std::string PlacementCheck::describe() const {
  static const char* const kSlots[6] = {"lw", "rw", "left leg", "right leg", "head", "pelvis"};
  const auto& names = body::smpl_joint_names();
  std::ostringstream s;
  for (int i = 0; i < 6; ++i) {
    s << "  slot " << kSlots[i] << ": expected " << names[expected_joint[i]] << " (" << std::fixed
      << std::setprecision(1) << expected_dispersion[i] * kRadToDeg << "°), best match "
      << names[best_joint[i]] << " (" << best_dispersion[i] * kRadToDeg << "°)"
      << (best_joint[i] == expected_joint[i] ? "" : "  <-- differs") << (i < 5 ? "\n" : "");
  }
  return s.str();
}

PlacementCheck check_sensor_placement(const at::Tensor& ori, const at::Tensor& global_rot,
                                      const std::array<int, 6>& expected_joints) {
  MP_CHECK_SHAPE(ori, {-1, 6, 3, 3}, "TotalCapture ori");
  MP_CHECK_SHAPE(global_rot, {ori.size(0), body::kNumJoints, 3, 3}, "GT global rotations");
  PlacementCheck check;
  for (int slot = 0; slot < 6; ++slot) {
    const auto sensor = ori.select(1, slot);
    check.expected_joint[slot] = expected_joints[slot];
    check.expected_dispersion[slot] =
        rotation_dispersion(global_rot.select(1, expected_joints[slot]), sensor);
    check.best_joint[slot] = expected_joints[slot];
    check.best_dispersion[slot] = check.expected_dispersion[slot];
    for (const int bone : kCandidateBones) {
      const double d = rotation_dispersion(global_rot.select(1, bone), sensor);
      if (d < check.best_dispersion[slot] - 1e-9) {
        check.best_dispersion[slot] = d;
        check.best_joint[slot] = bone;
      }
    }
  }
  return check;
}

std::pair<int, std::string> totalcapture_sequence_id(const std::string& file_name) {
  static const std::regex pattern("[sS](\\d+)_(.+)\\.pkl");
  std::smatch match;
  if (!std::regex_match(file_name, match, pattern)) return {0, ""};
  return {std::stoi(match[1].str()), lower(match[2].str())};
}

namespace {

const char* const kTotalCaptureKeys = "ori, acc, gt";

struct TotalCaptureFile {
  std::string relative;
  int subject = 0;
  std::string motion;
};

bool is_excluded(int subject, const std::string& motion) {
  return subject == 5 &&
         motion == "acting3";  // no SMPL poses; every consumer skips it (docs/formats.md §4.2)
}

std::vector<TotalCaptureFile> find_totalcapture_files(const std::string& root,
                                                      ImportSummary& summary) {
  std::error_code ec;
  MP_CHECK_INPUT(fs::is_directory(root, ec), root + ": not a folder");
  std::vector<TotalCaptureFile> files;
  int64_t ignored = 0;
  for (auto it = fs::recursive_directory_iterator(
           root, fs::directory_options::follow_directory_symlink, ec);
       it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (ec) break;
    if (!it->is_regular_file(ec) || it->path().extension() != ".pkl") continue;
    const auto [subject, motion] = totalcapture_sequence_id(it->path().filename().string());
    const std::string relative = fs::relative(it->path(), root, ec).generic_string();
    if (subject == 0) {
      ++ignored;
      continue;
    }
    if (is_excluded(subject, motion)) {
      summary.notes.push_back(relative +
                              " left out (s5/acting3 has no SMPL poses; every consumer skips it)");
      continue;
    }
    files.push_back({relative, subject, motion});
  }
  if (ignored > 0) {
    summary.notes.push_back(std::to_string(ignored) +
                            " .pkl files not named s<k>_<motion>.pkl were ignored");
  }
  if (files.empty()) {
    throw Error::bad_input(
        root +
        ": no TotalCapture pickles named s<k>_<motion>.pkl (the DIP-format release, "
        "e.g. s1_acting1.pkl) found");
  }
  std::sort(files.begin(), files.end(), [](const TotalCaptureFile& a, const TotalCaptureFile& b) {
    return a.relative < b.relative;
  });
  return files;
}

// (subject, motion) -> gt_skel_gbl_pos.txt, and the same list in sorted folder order (compat).
struct ViconIndex {
  std::map<std::pair<int, std::string>, std::string> by_name;
  std::vector<std::string> sorted;
};

ViconIndex index_vicon(const std::string& root) {
  std::error_code ec;
  MP_CHECK_INPUT(fs::is_directory(root, ec), root + ": not a folder (--vicon)");
  const std::regex subject_pattern("[sS](\\d+)");
  ViconIndex index;
  std::vector<std::pair<std::string, std::string>> sorted;  // (S<k>/<motion>, file)
  for (const auto& subject_dir : fs::directory_iterator(root, ec)) {
    std::smatch match;
    const std::string subject_name = subject_dir.path().filename().string();
    if (!subject_dir.is_directory(ec) || !std::regex_match(subject_name, match, subject_pattern))
      continue;
    const int subject = std::stoi(match[1].str());
    for (const auto& motion_dir : fs::directory_iterator(subject_dir.path(), ec)) {
      const auto file = motion_dir.path() / "gt_skel_gbl_pos.txt";
      if (!motion_dir.is_directory(ec) || !fs::is_regular_file(file, ec)) continue;
      const std::string motion = lower(motion_dir.path().filename().string());
      if (is_excluded(subject, motion)) continue;
      index.by_name[{subject, motion}] = file.string();
      sorted.emplace_back(subject_name + "/" + motion_dir.path().filename().string(),
                          file.string());
    }
  }
  MP_CHECK_INPUT(!index.by_name.empty(), root +
                                             ": no S<k>/<motion>/gt_skel_gbl_pos.txt files (the "
                                             "official TotalCapture Vicon ground truth)");
  std::sort(sorted.begin(), sorted.end());
  for (auto& s : sorted) index.sorted.push_back(std::move(s.second));
  return index;
}

std::string order_string(const std::array<int64_t, 6>& order) {
  std::string s;
  for (const auto v : order) s += (s.empty() ? "" : ",") + std::to_string(v);
  return s;
}

}  // namespace

ImportSummary import_totalcapture(const TotalCaptureImportOptions& options) {
  options.validate();
  ImportRun run("totalcapture");
  ImportSummary& summary = run.summary;
  const auto files = run.found(find_totalcapture_files(options.source_dir, summary));
  const bool has_vicon = !options.vicon_dir.empty();
  ViconIndex vicon;
  if (has_vicon) {
    vicon = index_vicon(options.vicon_dir);
  } else {
    core::log_warning(
        "import totalcapture: no --vicon folder: translation is zero (has_translation = false) and "
        "the acceleration bias is estimated without root motion");
  }
  const auto model = run.load_body(options.body_model, "bias correction and joints");

  // Default (D10): reorder into (lw, rw, left leg, right leg, head, pelvis), bias at 60 Hz with
  // the lower-leg vertices, then 30 fps. Compat: the original's (a)-(d), (f).
  const auto order =
      options.compat ? std::array<int64_t, 6>{0, 1, 2, 3, 4, 5} : options.sensor_order;
  const auto& bias_sensors = sensor_set(options.compat ? "mobileposer" : "transpose");
  const double bias_fps = options.compat ? 30 : kTotalCaptureFps;  // s = 900 (compat) or 3600
  const double out_fps = options.compat ? kTotalCaptureFps : 30;
  const auto bias_vertices = sensor_vertices(*model, bias_sensors, true);
  const auto& expected = sensor_set("transpose").orientation_joints;
  if (options.compat) {
    summary.notes.push_back(
        "compat (D10): no sensor reordering, bias with s = 900 and thigh vertices, 60 fps "
        "stored, pickles and Vicon folders paired by list position");
  } else {
    summary.notes.push_back(
        "sensor order " + order_string(order) +
        "; the pocket slots (lp, rp) hold the lower-leg sensors (no thigh sensors in "
        "TotalCapture), sensor_set = transpose");
  }

  auto attributes = run.attributes(has_vicon, *model, options.body_model);
  attributes.fps = out_fps;
  attributes.sensor_set = options.compat ? "mobileposer" : "transpose";
  auto& writers = run.open_outputs(options.source_dir, attributes,
                                   {{"all", split_path(options.out_prefix, "")}});

  const auto order_index = at::tensor(std::vector<int64_t>(order.begin(), order.end()), at::kLong);
  int64_t truncated = 0;
  bool placement_checked = false;
  run.for_each_file(
      options.source_dir, files,
      [&](const TotalCaptureFile& file, const ConvertedSource& converted) {
        const size_t position = converted.index;
        const std::string& source = converted.path;
        auto ori =
            read_source_array(converted.npz, source, "ori", {-1, 6, 3, 3}, kTotalCaptureKeys);
        auto acc = read_source_array(converted.npz, source, "acc", {-1, 6, 3}, kTotalCaptureKeys);
        const auto gt = read_source_array(converted.npz, source, "gt", {-1, 72}, kTotalCaptureKeys);
        writers.count_file("all");

        // IMU and GT pose are cut to the shorter length (the original does the same).
        int64_t n = std::min({ori.size(0), acc.size(0), gt.size(0)});
        bool mismatch = ori.size(0) != acc.size(0) || acc.size(0) != gt.size(0);
        at::Tensor tran;
        if (has_vicon) {
          std::string vicon_file;
          if (options.compat) {
            if (position < vicon.sorted.size()) vicon_file = vicon.sorted[position];
          } else {
            const auto it = vicon.by_name.find({file.subject, file.motion});
            if (it != vicon.by_name.end()) vicon_file = it->second;
          }
          if (vicon_file.empty()) {
            summary.skip(file.relative, "no Vicon file",
                         "no S" + std::to_string(file.subject) + "/" + file.motion +
                             "/gt_skel_gbl_pos.txt under " + options.vicon_dir);
            return;
          }
          const auto positions = read_vicon_positions(vicon_file);
          tran = vicon_translation(positions.joint("Spine", vicon_file));
          mismatch = mismatch || tran.size(0) != n;
          n = std::min(n, tran.size(0));
          tran = tran.narrow(0, 0, n);
        } else {
          tran = at::zeros({n, 3}, at::kDouble);
        }
        if (mismatch) ++truncated;
        if (n < 2) {
          summary.skip(file.relative, "too short", std::to_string(n) + " frames");
          return;
        }
        ori = ori.narrow(0, 0, n).index_select(1, order_index);
        acc = acc.narrow(0, 0, n).index_select(1, order_index);
        const auto pose =
            core::axis_angle_to_matrix(gt.narrow(0, 0, n).reshape({n, body::kNumJoints, 3}));
        if (!at::isfinite(ori).all().item<bool>() || !at::isfinite(acc).all().item<bool>() ||
            !at::isfinite(pose).all().item<bool>()) {
          summary.skip(file.relative, "non-finite values", "NaN or infinity in ori, acc or gt");
          return;
        }
        const auto pose_f = pose.to(at::kFloat);
        const auto tran_f = tran.to(at::kFloat);
        const auto posed = body::pose_body(*model, pose_f, at::Tensor(), tran_f, bias_vertices);
        if (!placement_checked) {
          placement_checked = true;
          const auto check = check_sensor_placement(ori, posed.kinematics.global_rot, expected);
          if (check.ok()) {
            summary.notes.push_back("sensor placement check on " + file.relative +
                                    ": every slot matches its bone");
          } else {
            core::log_warning(
                "import totalcapture: SENSOR PLACEMENT CHECK FAILED on " + file.relative +
                " (sensor order " + order_string(order) +
                "): R_bone(t)ᵀ·R_sensor(t) is not constant for the expected bones:\n" +
                check.describe() +
                "\n  the slots may hold the wrong sensors; check --sensor-order");
            summary.notes.push_back("sensor placement check FAILED on " + file.relative +
                                    " (see the warning)");
          }
        }
        const auto synthetic = synthesize_acceleration(posed.vertices.to(at::kDouble), bias_fps);
        acc = correct_acc_bias(acc, synthetic);
        at::Tensor pose_out = pose, tran_out = tran;
        if (!options.compat) {  // 60 -> 30 fps: every second frame from frame 0 (D10)
          const auto keep = at::arange(0, n, 2, at::kLong);
          acc = acc.index_select(0, keep);
          ori = ori.index_select(0, keep);
          pose_out = pose.index_select(0, keep);
          tran_out = tran.index_select(0, keep);
        }
        writers.append("all",
                       make_real_record(*model, file.relative, acc.narrow(1, 0, io::kNumSlots),
                                        ori.narrow(1, 0, io::kNumSlots), pose_out,
                                        has_vicon ? tran_out : at::Tensor(), out_fps));
      });
  if (truncated > 0) {
    summary.notes.push_back(
        std::to_string(truncated) +
        " sequences with length mismatches (IMU, GT pose, Vicon) cut to the shorter length");
  }
  if (options.compat && has_vicon && vicon.sorted.size() != files.size()) {
    summary.notes.push_back("compat pairing by list position: " + std::to_string(files.size()) +
                            " pickles but " + std::to_string(vicon.sorted.size()) +
                            " Vicon folders");
  }
  return run.finish();
}

}  // namespace mp::data
