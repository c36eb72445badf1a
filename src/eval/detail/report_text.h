// Text shared by the report tables (report.cpp, which defines these) and the SVG plots
// (plots.cpp), so both name groups, modes and numbers alike.
#pragma once

#include <string>
#include <vector>

#include "eval/evaluate.h"

namespace mp::eval::detail {

// Shortest default-stream text of `v` ("1", "0.5", "30"), for axis ticks and column headers.
std::string number_label(double v);
// "online + physics, default definitions" and the like.
std::string mode_text(const EvalReport& report);
// The report's groups in table order: every combo, then "mean".
std::vector<const GroupSummary*> groups(const EvalReport& report);

}  // namespace mp::eval::detail
