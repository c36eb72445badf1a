// Writes the seeds of our own formats into corpus/<target>/ (make_corpus.sh runs it beside
// make_corpus.py, which writes what numpy and PyTorch write). Small on purpose: libFuzzer mutates
// faster the shorter an input, and the structure is what the seeds are for.
#include <ATen/ATen.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/rotations.h"
#include "io/detail/zip.h"
#include "io/npy.h"
#include "io/npz.h"
#include "io/pt_dataset.h"
#include "io/state_dict.h"
#include "live/calibration.h"
#include "live/packet.h"
#include "live/sensorlogger.h"

namespace fs = std::filesystem;
namespace io = mp::io;
namespace live = mp::live;

namespace {

void write_bytes(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << bytes;
}

void copy_into(const fs::path& file, const fs::path& dir) {
  fs::create_directories(dir);
  fs::copy_file(file, dir / file.filename(), fs::copy_options::overwrite_existing);
}

live::DevicePacket packet(live::Device device, double t, bool euler) {
  live::DevicePacket p;
  p.device = device;
  p.unix_s = 1700000000.0 + t;
  p.sensor_s = 1000.0 + t;
  p.acc_g = {0.01, -0.02, 0.98};
  const double half = 0.3 * t;
  p.quat_xyzw = {0, 0, std::sin(half), std::cos(half)};
  p.has_euler = euler;
  if (euler) p.euler_rad = {0.1, 0.2, 0.3};
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_write_seeds CORPUS_DIR\n");
    return 2;
  }
  const fs::path corpus = argv[1];
  const fs::path tmp = fs::temp_directory_path() / "mp_fuzz_seeds";
  fs::create_directories(tmp);

  // npy / npz: our encoder's dtypes and strings; the npz twice (stored and deflated).
  const at::Tensor small = at::arange(6, at::kFloat).reshape({2, 3});
  auto npy = [](const std::vector<uint8_t>& b) { return std::string(b.begin(), b.end()); };
  write_bytes(corpus / "npy/ours_f4.npy", npy(io::encode_npy(small)));
  write_bytes(corpus / "npy/ours_i8.npy", npy(io::encode_npy(at::arange(-2, 3, at::kLong))));
  write_bytes(corpus / "npy/ours_b1.npy", npy(io::encode_npy(at::ones({3}, at::kBool))));
  write_bytes(corpus / "npy/ours_u4.npy", npy(io::encode_npy_strings({"male", "female"}, false)));
  write_bytes(corpus / "npy/ours_s0d.npy", npy(io::encode_npy_strings({"neutral"}, true)));
  for (const bool compress : {false, true}) {
    const fs::path path = tmp / (compress ? "ours_deflated.npz" : "ours_stored.npz");
    io::NpzWriter writer(path.string(), compress);
    writer.add("poses", small.to(at::kDouble));
    writer.add("trans", at::zeros({2, 3}));
    writer.add_string("gender", "female");
    writer.add("mocap_framerate", at::scalar_tensor(60.0, at::kDouble));
    writer.close();
    copy_into(path, corpus / "npz");
    copy_into(path, corpus / "zip");
  }

  // Weights: a state dict as save_state_dict writes it.
  const fs::path weights = tmp / "ours.pth";
  io::save_state_dict(weights.string(),
                      {{"layer.weight", small}, {"layer.bias", at::zeros({2}, at::kDouble)}});
  copy_into(weights, corpus / "state_dict");
  copy_into(weights, corpus / "zip");
  // The pickle alone: data.pkl of that zip, as torch_zip.cpp hands it to unpickle().
  {
    const io::detail::ZipReader zip(weights.string());
    for (const std::string& name : zip.names()) {
      if (name.size() >= 8 && name.compare(name.size() - 8, 8, "data.pkl") == 0) {
        const auto bytes = zip.read(name);
        write_bytes(corpus / "pickle/ours_state_dict.pkl", std::string(bytes.begin(), bytes.end()));
      }
    }
  }

  // A processed .pt dataset in the original's AMASS layout, as save_tensor_lists writes it.
  const fs::path pt = tmp / "ours_amass.pt";
  const at::Tensor eye = at::eye(3).expand({2, 24, 3, 3}).contiguous();
  io::save_tensor_lists(pt.string(), {{"joint", {at::zeros({2, 24, 3})}},
                                      {"pose", {eye}},
                                      {"shape", {at::zeros({10})}},
                                      {"tran", {at::zeros({2, 3})}},
                                      {"acc", {at::zeros({2, 6, 3})}},
                                      {"ori", {at::eye(3).expand({2, 6, 3, 3}).contiguous()}},
                                      {"contact", {at::zeros({2, 2}, at::kInt)}}});
  copy_into(pt, corpus / "pt_dataset");

  // The HDF5 target reads its input as choices (dataset_fuzz.cpp): zeros, all ones and a few
  // fixed-seed random streams make files of every kind from the start.
  write_bytes(corpus / "dataset/zeros.bin", std::string(64, '\0'));
  write_bytes(corpus / "dataset/ones.bin", std::string(256, '\xff'));
  std::mt19937 random(1);
  for (int k = 0; k < 4; ++k) {
    std::string bytes(512, '\0');
    for (char& c : bytes) c = static_cast<char>(random() & 0xff);
    write_bytes(corpus / ("dataset/random_" + std::to_string(k) + ".bin"), bytes);
  }

  // Calibration, as `live --calibrate` saves it.
  live::Calibration calibration;
  live::DeviceCalibration device;
  device.acc_offset = Eigen::Vector3d(0.1, 0, -0.2);
  calibration.devices[0] = device;
  calibration.devices[3] = device;
  const fs::path cal = tmp / "ours_calibration.json";
  live::save_calibration(cal.string(), calibration);
  copy_into(cal, corpus / "calibration");

  // Datagrams of the app: 9 and 12 floats, each device, and `stop`.
  for (int d = 0; d < live::kNumDevices; ++d) {
    const auto dev = static_cast<live::Device>(d);
    write_bytes(corpus / "packet" / (std::string(live::device_name(dev)) + ".txt"),
                live::format_packet(packet(dev, 0.5, d % 2 == 1)));
  }
  write_bytes(corpus / "packet/stop.txt", "stop");

  // Sensor Logger messages of a phone, a watch and earbuds under each convention, several per
  // input (NUL-separated, as sensorlogger_fuzz.cpp splits them).
  const struct {
    live::Device device;
    live::SlKind kind;
  } sources[] = {{live::Device::kRightPhone, live::SlKind::kPhone},
                 {live::Device::kLeftWatch, live::SlKind::kWatch},
                 {live::Device::kRightHeadphone, live::SlKind::kHeadphone}};
  for (const auto mode : {live::SlConventionMode::kIos, live::SlConventionMode::kAndroid}) {
    for (const auto& source : sources) {
      std::string input;
      for (int m = 0; m < 3; ++m) {
        std::vector<live::SlReading> readings;
        for (int r = 0; r < 2; ++r) {
          const auto more = live::to_sensorlogger_readings(
              packet(source.device, 0.01 * (2 * m + r), false), source.kind, mode, 0.2);
          readings.insert(readings.end(), more.begin(), more.end());
        }
        if (m > 0) input.push_back('\0');
        input += live::sensorlogger_message(m, "session-1", "device-1", readings);
      }
      write_bytes(corpus / "sensorlogger" /
                      (std::string(mode == live::SlConventionMode::kIos ? "ios_" : "android_") +
                       live::sl_kind_name(source.kind) + ".json"),
                  input);
    }
  }

  // Config: the options our own writer renders (train sidecars), beside configs/*.toml copied in
  // by make_corpus.sh; the first line is a --set assignment (config_fuzz.cpp).
  mp::core::Config config;
  config.set_double("physics.kp_angular", 3000);
  config.set_int_list("train.combos", {1, 3});
  config.set_string("data.source", "amass");
  write_bytes(corpus / "config/ours_sidecar.toml", "train.lr=0.001\n" + config.to_toml());

  fs::remove_all(tmp);
  return 0;
}
