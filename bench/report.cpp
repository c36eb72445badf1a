// Benchmark report formatting.
#include "bench/report.h"

#include <cmath>
#include <cstdio>
#include <numeric>
#include <sstream>

#include "core/json.h"
#include "core/version.h"

namespace mp::bench {
namespace {
std::string number(double v) {
  char buffer[64];
  if (std::abs(v) >= 100) {
    std::snprintf(buffer, sizeof buffer, "%.0f", v);
  } else if (std::abs(v) >= 1) {
    std::snprintf(buffer, sizeof buffer, "%.2f", v);
  } else {
    std::snprintf(buffer, sizeof buffer, "%.4f", v);
  }
  return buffer;
}
}  // namespace

double BenchmarkFigure::mean() const {
  return samples.empty() ? NAN
                         : std::accumulate(samples.begin(), samples.end(), 0.0) / samples.size();
}

double BenchmarkFigure::sd() const {
  if (samples.size() < 2) return 0;
  const double m = mean();
  double sum = 0;
  for (double s : samples) sum += (s - m) * (s - m);
  return std::sqrt(sum / static_cast<double>(samples.size() - 1));
}

std::string BenchmarkReport::markdown() const {
  std::ostringstream out;
  out << title << " — " << machine
      << "\n\n| figure | mean ± sd | unit | runs | target |\n|---|---|---|---|---|\n";
  for (const auto& f : figures) {
    out << "| " << f.name << " | " << number(f.mean()) << " ± " << number(f.sd()) << " | " << f.unit
        << " | " << f.samples.size() << " | " << (f.target.empty() ? "" : f.target) << " |\n";
  }
  if (!notes.empty()) out << "\n" << notes << "\n";
  return out.str();
}

std::string BenchmarkReport::json() const {
  core::Json out;
  out["title"] = title;
  out["machine"] = machine;
  // Which build measured it, so figures can be compared across commits.
  out["version"] = core::version();
  out["commit"] = core::build_commit();
  // A figure without samples has a NaN mean, written as null.
  for (const auto& f : figures) {
    out[f.key] = f.mean();
    out[f.key + "_sd"] = f.sd();
  }
  return core::json_text(out) + "\n";
}

}  // namespace mp::bench
