// IMU recording CSV reader (layout in imu_csv.h).
#include "infer/imu_csv.h"

#include <ATen/ATen.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

#include "core/error.h"
#include "core/rotations.h"
#include "data/sensor_set.h"

namespace mp::infer {

namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::stringstream s(line);
  while (std::getline(s, cell, ',')) {
    while (!cell.empty() && (cell.back() == '\r' || cell.back() == ' ')) cell.pop_back();
    while (!cell.empty() && cell.front() == ' ') cell.erase(cell.begin());
    cells.push_back(cell);
  }
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

// NaN for an empty cell or "nan"; kBadInput for anything that is not a number.
double parse_cell(const std::string& cell, const std::string& where) {
  if (cell.empty() || cell == "nan" || cell == "NaN" || cell == "NAN") return std::nan("");
  char* end = nullptr;
  const double v = std::strtod(cell.c_str(), &end);
  MP_CHECK_INPUT(end != cell.c_str() && *end == '\0',
                 where + ": expected a number, found '" + cell + "'");
  return v;
}

}  // namespace

std::array<std::string, 36> imu_csv_columns() {
  std::array<std::string, 36> names;
  names[0] = "t";
  const char* fields[7] = {"ax", "ay", "az", "qw", "qx", "qy", "qz"};
  for (int s = 0; s < 5; ++s) {
    for (int f = 0; f < 7; ++f)
      names[1 + s * 7 + f] = std::string(data::slot_names()[s]) + "_" + fields[f];
  }
  return names;
}

ImuRecording read_imu_csv(const std::string& path) {
  std::ifstream in(path);
  MP_CHECK_INPUT(static_cast<bool>(in), path + ": cannot read: no such file");
  std::string line;
  MP_CHECK_INPUT(static_cast<bool>(std::getline(in, line)), path + ": no header line");
  const auto header = split(line);
  std::map<std::string, size_t> index;
  for (size_t i = 0; i < header.size(); ++i) index[header[i]] = i;
  const auto names = imu_csv_columns();
  std::array<size_t, 36> column{};
  for (size_t c = 0; c < names.size(); ++c) {
    const auto it = index.find(names[c]);
    MP_CHECK_INPUT(it != index.end(), path + ": line 1: " + names[c] +
                                          ": missing column; expected t and <slot>_ax..<slot>_qz "
                                          "for slots lw, rw, lp, rp, h");
    column[c] = it->second;
  }

  std::vector<std::array<double, 36>> rows;
  for (int64_t number = 2; std::getline(in, line); ++number) {
    if (line.empty() || line == "\r") continue;
    const auto cells = split(line);
    const std::string where = path + ": line " + std::to_string(number);
    MP_CHECK_INPUT(cells.size() == header.size(),
                   where + ": expected " + std::to_string(header.size()) + " cells, found " +
                       std::to_string(cells.size()));
    std::array<double, 36> row{};
    for (size_t c = 0; c < names.size(); ++c) {
      row[c] = parse_cell(cells[column[c]], where + ": " + names[c]);
    }
    MP_CHECK_INPUT(std::isfinite(row[0]), where + ": t: expected a number, found an empty cell");
    if (!rows.empty()) {
      MP_CHECK_INPUT(row[0] > rows.back()[0], where + ": t: expected increasing times, found " +
                                                  std::to_string(row[0]) + " after " +
                                                  std::to_string(rows.back()[0]));
    }
    rows.push_back(row);
  }
  MP_CHECK_INPUT(!rows.empty(), path + ": no frames");

  const int64_t T = static_cast<int64_t>(rows.size());
  ImuRecording r;
  r.time = at::empty({T}, at::kDouble);
  r.acc = at::zeros({T, 5, 3}, at::kFloat);
  auto quaternions = at::zeros({T, 5, 4}, at::kDouble);
  for (int s = 0; s < 5; ++s) {
    const size_t first = 1 + s * 7;
    int64_t filled = 0;
    for (const auto& row : rows) {
      bool all = true, any = false;
      for (size_t f = 0; f < 7; ++f) {
        all = all && std::isfinite(row[first + f]);
        any = any || std::isfinite(row[first + f]);
      }
      MP_CHECK_INPUT(all || !any, path + ": line " + std::to_string(2 + (&row - rows.data())) +
                                      ": " + names[first] + "..: expected all 7 values of slot " +
                                      data::slot_names()[s] + " or none");
      filled += all ? 1 : 0;
    }
    MP_CHECK_INPUT(filled == 0 || filled == T,
                   path + ": " + names[first] + ": slot " + data::slot_names()[s] +
                       " has values on " + std::to_string(filled) + " of " + std::to_string(T) +
                       " rows; expected all or none");
    r.present[s] = filled == T;
  }
  double* tp = r.time.data_ptr<double>();
  float* ap = r.acc.data_ptr<float>();
  double* qp = quaternions.data_ptr<double>();
  for (int64_t t = 0; t < T; ++t) {
    tp[t] = rows[t][0];
    for (int s = 0; s < 5; ++s) {
      if (!r.present[s]) continue;
      const size_t first = 1 + s * 7;
      for (int k = 0; k < 3; ++k) ap[(t * 5 + s) * 3 + k] = static_cast<float>(rows[t][first + k]);
      double norm = 0;
      for (int k = 0; k < 4; ++k) {
        qp[(t * 5 + s) * 4 + k] = rows[t][first + 3 + k];
        norm += rows[t][first + 3 + k] * rows[t][first + 3 + k];
      }
      MP_CHECK_INPUT(norm > 1e-12, path + ": line " + std::to_string(t + 2) + ": " +
                                       names[first + 3] + ": zero quaternion");
    }
  }
  r.ori = core::quaternion_to_matrix(quaternions).to(at::kFloat);
  for (int s = 0; s < 5; ++s) {
    if (!r.present[s]) r.ori.select(1, s).zero_();
  }
  r.ori = r.ori.contiguous();
  return r;
}

}  // namespace mp::infer
