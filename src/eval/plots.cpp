// SVG plots of an evaluation report, written as text (no plotting library): error bars per
// combo and translation error lines. The report files and tables are report.cpp's.
#include "eval/plots.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"
#include "eval/detail/report_text.h"
#include "io/table.h"

namespace mp::eval {

std::string markup_escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

namespace {

const char* const kPalette[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b",
                                "#e377c2", "#7f7f7f", "#bcbd22", "#17becf", "#393b79", "#ad494a"};

std::string color(size_t i) { return kPalette[i % (sizeof(kPalette) / sizeof(kPalette[0]))]; }

// A "nice" axis maximum and tick step (1, 2, 5 × 10^k) covering `max_value`.
std::pair<double, double> nice_axis(double max_value) {
  if (!(max_value > 0) || !std::isfinite(max_value)) return {1, 0.2};
  const double raw = max_value / 5;
  const double magnitude = std::pow(10, std::floor(std::log10(raw)));
  double step = magnitude;
  for (const double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * magnitude;
    if (step >= raw) break;
  }
  return {std::ceil(max_value / step) * step, step};
}

std::string svg_number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.1f", v);
  return buffer;
}

std::string tick_label(double v) {
  std::ostringstream s;
  s << std::round(v * 1000) / 1000;
  return s.str();
}

struct Frame {
  double left, top, width, height;
};

// Axes, horizontal grid and y ticks of one panel.
void draw_axes(std::ostringstream& o, const Frame& f, double y_max, double y_step,
               const std::string& y_label) {
  for (double y = 0; y <= y_max + y_step / 2; y += y_step) {
    const double py = f.top + f.height - y / y_max * f.height;
    o << "<line x1=\"" << svg_number(f.left) << "\" y1=\"" << svg_number(py) << "\" x2=\""
      << svg_number(f.left + f.width) << "\" y2=\"" << svg_number(py) << "\" stroke=\"#ddd\"/>\n";
    o << "<text x=\"" << svg_number(f.left - 6) << "\" y=\"" << svg_number(py + 4)
      << "\" text-anchor=\"end\" font-size=\"11\">" << tick_label(y) << "</text>\n";
  }
  o << "<line x1=\"" << svg_number(f.left) << "\" y1=\"" << svg_number(f.top) << "\" x2=\""
    << svg_number(f.left) << "\" y2=\"" << svg_number(f.top + f.height) << "\" stroke=\"#333\"/>\n";
  o << "<line x1=\"" << svg_number(f.left) << "\" y1=\"" << svg_number(f.top + f.height)
    << "\" x2=\"" << svg_number(f.left + f.width) << "\" y2=\"" << svg_number(f.top + f.height)
    << "\" stroke=\"#333\"/>\n";
  const double cy = f.top + f.height / 2;
  o << "<text x=\"" << svg_number(f.left - 48) << "\" y=\"" << svg_number(cy)
    << "\" font-size=\"12\" "
    << "text-anchor=\"middle\" transform=\"rotate(-90 " << svg_number(f.left - 48) << " "
    << svg_number(cy) << ")\">" << markup_escape(y_label) << "</text>\n";
}

std::string svg_header(double width, double height, const std::string& title) {
  std::ostringstream o;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
    << "\" viewBox=\"0 0 " << width << " " << height << "\" font-family=\"sans-serif\">\n";
  o << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  o << "<text x=\"" << width / 2 << "\" y=\"22\" text-anchor=\"middle\" font-size=\"15\">"
    << markup_escape(title) << "</text>\n";
  return o.str();
}

int metric_index(const EvalReport& r, const std::string& key) {
  const auto& metrics = reported_metrics(r.compat);
  for (size_t i = 0; i < metrics.size(); ++i) {
    if (metrics[i].key == key) return static_cast<int>(i);
  }
  MP_CHECK(false, "no reported metric " + key);
  return 0;
}

// Bars of one metric per group.
void draw_bars(std::ostringstream& o, const EvalReport& r, const Frame& f, int metric,
               const std::string& y_label) {
  const auto g = detail::groups(r);
  double max_value = 0;
  for (const auto* s : g) {
    if (std::isfinite(s->values[metric].mean))
      max_value = std::max(max_value, s->values[metric].mean);
  }
  const auto [y_max, y_step] = nice_axis(max_value);
  draw_axes(o, f, y_max, y_step, y_label);
  const double slot = f.width / static_cast<double>(g.size());
  for (size_t i = 0; i < g.size(); ++i) {
    const double v = g[i]->values[metric].mean;
    const double x = f.left + slot * static_cast<double>(i) + slot * 0.15;
    const double cx = f.left + slot * (static_cast<double>(i) + 0.5);
    if (std::isfinite(v)) {
      const double h = v / y_max * f.height;
      o << "<rect x=\"" << svg_number(x) << "\" y=\"" << svg_number(f.top + f.height - h)
        << "\" width=\"" << svg_number(slot * 0.7) << "\" height=\"" << svg_number(h)
        << "\" fill=\"" << (g[i]->name == "mean" ? std::string("#333") : color(i)) << "\"/>\n";
      o << "<text x=\"" << svg_number(cx) << "\" y=\"" << svg_number(f.top + f.height - h - 3)
        << "\" text-anchor=\"middle\" font-size=\"10\">" << io::format_fixed(v, 1) << "</text>\n";
    } else {
      o << "<text x=\"" << svg_number(cx) << "\" y=\"" << svg_number(f.top + f.height - 4)
        << "\" text-anchor=\"middle\" font-size=\"10\">n/a</text>\n";
    }
    o << "<text x=\"" << svg_number(cx) << "\" y=\"" << svg_number(f.top + f.height + 14)
      << "\" text-anchor=\"middle\" font-size=\"10\">" << markup_escape(g[i]->name) << "</text>\n";
  }
}

// One line per group over `xs`; the mean thick and dark.
std::string line_chart(const EvalReport& r, const std::string& title, const std::vector<double>& xs,
                       const std::string& x_label, const std::string& x_unit,
                       const std::vector<double> GroupSummary::*series) {
  const double width = 860, height = 460;
  const Frame f{80, 45, 600, 340};
  std::ostringstream o;
  o << svg_header(width, height, title);
  const auto g = detail::groups(r);
  double max_value = 0;
  bool any = false;
  for (const auto* s : g) {
    for (const double v : s->*series) {
      if (std::isfinite(v)) {
        max_value = std::max(max_value, v);
        any = true;
      }
    }
  }
  const auto [y_max, y_step] = nice_axis(max_value);
  draw_axes(o, f, y_max, y_step, "error (cm)");
  const double x_min = xs.empty() ? 0 : std::min(0.0, *std::min_element(xs.begin(), xs.end()));
  const double x_max = xs.empty() ? 1 : *std::max_element(xs.begin(), xs.end());
  const auto px = [&](double x) {
    return f.left + (x - x_min) / (x_max - x_min > 0 ? x_max - x_min : 1) * f.width;
  };
  for (const double x : xs) {
    o << "<text x=\"" << svg_number(px(x)) << "\" y=\"" << svg_number(f.top + f.height + 16)
      << "\" text-anchor=\"middle\" font-size=\"11\">" << detail::number_label(x) << "</text>\n";
  }
  o << "<text x=\"" << svg_number(f.left + f.width / 2) << "\" y=\""
    << svg_number(f.top + f.height + 36) << "\" text-anchor=\"middle\" font-size=\"12\">"
    << markup_escape(x_label + " (" + x_unit + ")") << "</text>\n";
  if (!any) {
    const std::string why = !r.not_applicable.empty()
                                ? "n/a: the dataset has no ground-truth translation (D8)"
                                : "no item long enough for these windows";
    o << "<text x=\"" << svg_number(f.left + f.width / 2) << "\" y=\""
      << svg_number(f.top + f.height / 2)
      << "\" text-anchor=\"middle\" font-size=\"14\" fill=\"#a00\">" << markup_escape(why)
      << "</text>\n";
  }
  for (size_t i = 0; i < g.size() && any; ++i) {
    const bool mean = g[i]->name == "mean";
    const std::string stroke = mean ? "#111" : color(i);
    std::string points;
    const auto& values = g[i]->*series;
    for (size_t k = 0; k < values.size() && k < xs.size(); ++k) {
      if (!std::isfinite(values[k])) continue;
      const double x = px(xs[k]), y = f.top + f.height - values[k] / y_max * f.height;
      points += svg_number(x) + "," + svg_number(y) + " ";
      o << "<circle cx=\"" << svg_number(x) << "\" cy=\"" << svg_number(y) << "\" r=\""
        << (mean ? 3.5 : 2.5) << "\" fill=\"" << stroke << "\"/>\n";
    }
    if (!points.empty()) {
      o << "<polyline fill=\"none\" stroke=\"" << stroke << "\" stroke-width=\"" << (mean ? 3 : 1.5)
        << "\" points=\"" << points << "\"/>\n";
    }
    const double ly = f.top + 10 + 18 * static_cast<double>(i);
    o << "<line x1=\"" << svg_number(f.left + f.width + 25) << "\" y1=\"" << svg_number(ly)
      << "\" x2=\"" << svg_number(f.left + f.width + 45) << "\" y2=\"" << svg_number(ly)
      << "\" stroke=\"" << stroke << "\" stroke-width=\"" << (mean ? 3 : 1.5) << "\"/>\n";
    o << "<text x=\"" << svg_number(f.left + f.width + 50) << "\" y=\"" << svg_number(ly + 4)
      << "\" font-size=\"11\">" << markup_escape(g[i]->name) << "</text>\n";
  }
  o << "</svg>\n";
  return o.str();
}

}  // namespace

std::string svg_combo_errors(const EvalReport& r) {
  const double width = 900, height = 560;
  std::ostringstream o;
  o << svg_header(width, height, "Error per device combo (" + detail::mode_text(r) + ")");
  draw_bars(o, r, Frame{80, 50, 790, 190}, metric_index(r, "mpjre_deg"),
            reported_metrics(r.compat)[static_cast<size_t>(metric_index(r, "mpjre_deg"))].label);
  draw_bars(o, r, Frame{80, 310, 790, 190}, metric_index(r, "mpjpe_cm"),
            reported_metrics(r.compat)[static_cast<size_t>(metric_index(r, "mpjpe_cm"))].label);
  o << "</svg>\n";
  return o.str();
}

std::string svg_translation_vs_distance(const EvalReport& r) {
  return line_chart(r, "Cumulative translation error vs distance travelled", r.distances_m,
                    "distance travelled", "m", &GroupSummary::cumulative_cm);
}

std::string svg_translation_vs_time(const EvalReport& r) {
  return line_chart(r, "Root translation error vs time window", r.time_windows_s, "window", "s",
                    &GroupSummary::te_by_window_cm);
}

}  // namespace mp::eval
