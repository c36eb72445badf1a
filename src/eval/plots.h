// SVG plots of an evaluation report (self-contained, no library): MPJRE and MPJPE bars per
// combo, translation error vs distance travelled and vs time window. Tables: report.h.
#pragma once

#include <string>

#include "eval/evaluate.h"

namespace mp::eval {

// & < > " as XML/HTML entities: text and attribute values of the SVG plots and the HTML report.
std::string markup_escape(const std::string& s);

std::string svg_combo_errors(const EvalReport& report);  // MPJRE and MPJPE bars per combo
std::string svg_translation_vs_distance(const EvalReport& report);  // cumulative error, 1..7 m
std::string svg_translation_vs_time(const EvalReport& report);      // windowed error per window

}  // namespace mp::eval
