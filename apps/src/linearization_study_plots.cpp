// The linearisation study's plots (gnuplot, pngcairo), written as scripts with inline data blocks:
//   1-D: the study metric against the swept value (log–log when both span a decade), the threshold,
//        the envelope's bounds, the fitted small-amplitude slope, unstable and failed points marked;
//   2-D: a heat map of the metric (one cell per grid point, log colour scale) with the threshold
//        contour, unstable cells hatched and failed points marked.
#include "aero/app/linearization_study.hpp"
#include "aero/app/output_files.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <system_error>

namespace aero::app {
namespace {

std::string label_of(const SweepAxis& a) { return a.unit == "-" ? a.key : fmt::format("{} [{}]", a.key, a.unit); }

/// Whether an axis is shown logarithmically: all values > 0 spanning at least a decade.
bool log_axis(const std::vector<double>& values) {
  if (values.empty()) return false;
  const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
  return *lo > 0.0 && *hi >= 10.0 * *lo;
}

std::string metric_label(const StudySpec& spec, bool closed_loop) {
  const std::string scale = closed_loop ? "|demand|" : "max |traction linear|";
  if (spec.metric == "relative_error_pct") return "relative error: max |traction nonlinear - linear| / " + scale + " [%]";
  if (spec.metric == "rms_relative_error_pct") return "RMS (traction nonlinear - linear) / " + scale + " [%]";
  if (spec.metric == "steady_state_difference_pct") return "|steady-state difference| / " + scale + " [%]";
  if (spec.metric == "overshoot_difference_pct") return "overshoot difference [% points]";
  return "settling-time difference [%]";
}

std::string title_of(const LinearizationStudy& s) {
  const std::string loop = s.closed_loop ? fmt::format("{} loop", to_string(s.base.controller.type))
                                         : "open-loop torque step";
  return fmt::format("Nonlinear plant vs its linearisation at each point ({}, aero model {}, t_end = {:g} s)", loop,
                     models::to_string(s.base.plant.base.aero_model), s.base.scenario.t_end_s);
}

/// Geometric or arithmetic cell edges around each grid value (for the heat map).
std::vector<double> cell_edges(std::vector<double> v, bool log) {
  std::sort(v.begin(), v.end());
  std::vector<double> edges(v.size() + 1);
  const auto mid = [log](double a, double b) { return log ? std::sqrt(a * b) : 0.5 * (a + b); };
  for (std::size_t i = 1; i < v.size(); ++i) edges[i] = mid(v[i - 1], v[i]);
  if (v.size() == 1) {
    edges[0] = log ? v[0] / 1.5 : v[0] - 0.5 * std::max(1.0, std::abs(v[0]));
    edges[1] = log ? v[0] * 1.5 : v[0] + 0.5 * std::max(1.0, std::abs(v[0]));
  } else {
    edges[0] = log ? v[0] * v[0] / edges[1] : 2 * v[0] - edges[1];
    edges.back() = log ? v.back() * v.back() / edges[v.size() - 1] : 2 * v.back() - edges[v.size() - 1];
  }
  return edges;
}

/// Colour-bar tics 1, 2, 5 per decade over [lo, hi].
std::string log_tics(double lo, double hi) {
  std::vector<std::string> tics;
  for (int e = static_cast<int>(std::floor(std::log10(lo))); e <= static_cast<int>(std::ceil(std::log10(hi))); ++e) {
    for (const double m : {1.0, 2.0, 5.0}) {
      const double t = m * std::pow(10.0, e);
      if (t >= lo && t <= hi) tics.push_back(fmt::format("{:g}", t));
    }
  }
  return fmt::format("{}", fmt::join(tics, ", "));
}

/// The fitted small-amplitude power law through the fitted points (relative error ∝ a^(p − 1)).
void append_fit(const LinearizationStudy& s, std::string& script, std::string& plots) {
  if (!s.small_amplitude_exponent || s.small_amplitude_points.empty()) return;
  {
    // The fitted power law through the fitted points: metric ∝ a^(p − 1) for the relative error.
    double sum = 0.0;
    double a_min = std::numeric_limits<double>::infinity(), a_max = 0.0;
    const double slope = *s.small_amplitude_exponent - 1.0;
    int n = 0;
    for (const StudyPoint& p : s.points) {
      if (std::find(s.small_amplitude_points.begin(), s.small_amplitude_points.end(), p.index) ==
          s.small_amplitude_points.end()) continue;
      const double amplitude = std::abs(p.values[0]);
      if (!(p.relative_error_pct > 0.0)) continue;
      sum += std::log(p.relative_error_pct) - slope * std::log(amplitude);
      a_min = std::min(a_min, amplitude);
      a_max = std::max(a_max, amplitude);
      ++n;
    }
    if (n > 0) {
      script += fmt::format("fit_c = {}\nfit_p = {}\n", std::exp(sum / n), slope);
      plots += fmt::format(", [{}:{}] fit_c * x**fit_p with lines lw 3 lc rgb '#27ae60' title 'fit over the {} smallest "
                           "amplitudes: |e| ~ a^{:.3f}, relative error ~ a^{:.3f}'",
                           a_min / 1.5, a_max * 4.0, n, *s.small_amplitude_exponent, slope);
    }
  }
}

/// A dotted vertical line and a label at each envelope bound.
void append_envelope_marks(const LinearizationStudy& s, std::string& script) {
  if (s.envelope) {
    for (const EnvelopeAxis& e : s.envelope->axes) {
      for (const auto* b : {&e.lower, &e.upper}) {
        if (!b->value) continue;
        script += fmt::format("set arrow from {0}, graph 0 to {0}, graph 1 nohead dt 3 lw 2 lc rgb '#8e44ad'\n"
                              "set label \"envelope bound\\n{0:.4g} {1}\\n({2})\" at {0}, graph 0.45 offset 0.8,0 "
                              "font ',10' tc rgb '#8e44ad'\n",
                              *b->value, e.unit, b->reason == "unstable" ? "loop unstable" : "error > threshold");
      }
    }
  }
}

std::string one_axis_script(const LinearizationStudy& s, const std::string& png) {
  const SweepAxis& a = s.spec.axes.front();
  const bool logx = log_axis(a.values);
  std::string ok, unstable, failed;
  double top = s.spec.threshold_pct;
  double bottom = s.spec.threshold_pct;
  for (const StudyPoint& p : s.points) {
    const double m = p.metric(s.spec.metric);
    const bool shown = p.status == PointStatus::kOk || p.status == PointStatus::kLinearUnstable;
    if (shown && std::isfinite(m) && m > 0.0) top = std::max(top, m), bottom = std::min(bottom, m);
  }
  bool logy = logx && top >= 10.0 * bottom;
  const double marker_y = logy ? top * 3.0 : top * 1.12;
  for (const StudyPoint& p : s.points) {
    const double m = p.metric(s.spec.metric);
    const bool finite = std::isfinite(m) && (!logy || m > 0.0);
    if (p.status == PointStatus::kOk && finite) ok += fmt::format("{} {}\n", p.values[0], m);
    if (p.status == PointStatus::kLinearUnstable) unstable += fmt::format("{} {}\n", p.values[0], finite ? m : marker_y);
    if (p.status != PointStatus::kOk && p.status != PointStatus::kLinearUnstable) {
      failed += fmt::format("{} {}\n", p.values[0], marker_y);
    }
  }
  std::string script = fmt::format(
      "set terminal pngcairo noenhanced size 1100,700 font 'Sans,11'\nset output '{}'\n"
      "set title \"{}\\nmetric {}, threshold {:g} %\" font ',12'\n"
      "set xlabel '{}'\nset ylabel '{}'\nset grid xtics ytics mxtics mytics lc rgb '#dddddd'\nset key top left box opaque\n",
      png, title_of(s), s.spec.metric, s.spec.threshold_pct, label_of(a), metric_label(s.spec, s.closed_loop));
  if (logx) script += "set logscale x\nset format x '%g'\n";
  if (logy) script += "set logscale y\nset format y '%g'\n";
  script += fmt::format("set yrange [{}:{}]\n", logy ? bottom / 3.0 : 0.0, logy ? top * 10.0 : top * 1.25);
  std::string plots = fmt::format("{} with lines dt 2 lw 2 lc rgb '#444444' title 'threshold {:g} %'", s.spec.threshold_pct,
                                  s.spec.threshold_pct);
  if (!ok.empty()) {
    script += "$ok << EOD\n" + ok + "EOD\n";
    plots += ", $ok using 1:2 with linespoints lw 2 pt 7 ps 1.2 lc rgb '#2471a3' title 'ok'";
  }
  if (!unstable.empty()) {
    script += "$unstable << EOD\n" + unstable + "EOD\n";
    plots += ", $unstable using 1:2 with points pt 9 ps 2.2 lc rgb '#d68910' title 'linearised loop unstable'";
  }
  if (!failed.empty()) {
    script += "$failed << EOD\n" + failed + "EOD\n";
    plots += ", $failed using 1:2 with points pt 2 ps 2.2 lw 2 lc rgb '#c0392b' title 'nonlinear diverged / failed (off scale)'";
  }
  if (s.spec.metric == "relative_error_pct" && logx && logy) append_fit(s, script, plots);
  append_envelope_marks(s, script);
  if (s.small_amplitude_exponent) {
    script += fmt::format("set label 'small-amplitude exponent of max|e|: {:.3f} (2 for a smooth plant)' at graph 0.98, "
                          "graph 0.04 right font ',11' front\n",
                          *s.small_amplitude_exponent);
  }
  return script + "plot " + plots + "\n";
}

std::string two_axis_script(const LinearizationStudy& s, const std::string& png) {
  const SweepAxis& ax = s.spec.axes[0];
  const SweepAxis& ay = s.spec.axes[1];
  const bool logx = log_axis(ax.values);
  const bool logy = log_axis(ay.values);
  // Cells indexed by grid position; values sorted for the edges, so find each value's rank.
  const auto rank = [](const std::vector<double>& v, double x) {
    return static_cast<std::size_t>(std::count_if(v.begin(), v.end(), [x](double y) { return y < x; }));
  };
  const std::vector<double> ex = cell_edges(ax.values, logx);
  const std::vector<double> ey = cell_edges(ay.values, logy);
  double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
  for (const StudyPoint& p : s.points) {
    const double m = p.metric(s.spec.metric);
    if (p.status == PointStatus::kOk && std::isfinite(m) && m > 0.0) lo = std::min(lo, m), hi = std::max(hi, m);
  }
  if (!std::isfinite(lo)) lo = s.spec.threshold_pct / 10.0, hi = s.spec.threshold_pct * 10.0;
  lo = std::min(lo, s.spec.threshold_pct / 2.0);
  hi = std::max(hi, s.spec.threshold_pct * 2.0);
  std::string cells, hatch, failed, grid;
  bool any_inside = false;
  // Contour data: log10 of the metric on the grid; failed points count as far outside (10⁶ %).
  for (std::size_t i = 0; i < ax.values.size(); ++i) {
    for (std::size_t j = 0; j < ay.values.size(); ++j) {
      const StudyPoint& p = s.points[grid_point(s.spec.axes, {i, j})];
      const double m = p.metric(s.spec.metric);
      const std::size_t ri = rank(ax.values, ax.values[i]);
      const std::size_t rj = rank(ay.values, ay.values[j]);
      const std::string box = fmt::format("{} {} {} {} {} {}", ax.values[i], ay.values[j], ex[ri], ex[ri + 1], ey[rj],
                                          ey[rj + 1]);
      const bool has_metric = std::isfinite(m) && m > 0.0;
      any_inside = any_inside || (p.status == PointStatus::kOk && std::isfinite(m) && m <= s.spec.threshold_pct);
      if (p.status == PointStatus::kOk || (p.status == PointStatus::kLinearUnstable && has_metric)) {
        cells += fmt::format("{} {}\n", box, has_metric ? std::clamp(m, lo, hi) : lo);
      }
      if (p.status == PointStatus::kLinearUnstable) hatch += box + "\n";
      if (p.status != PointStatus::kOk && p.status != PointStatus::kLinearUnstable) failed += box + "\n";
      const double z = p.status == PointStatus::kOk || p.status == PointStatus::kLinearUnstable
                           ? (has_metric ? std::log10(m) : std::log10(lo))
                           : 6.0;
      grid += fmt::format("{} {} {}\n", ax.values[i], ay.values[j], z);
    }
    grid += "\n";
  }
  std::string script = fmt::format(
      "set terminal pngcairo noenhanced size 1100,760 font 'Sans,11'\nset output '{}'\n"
      "$grid << EOD\n{}EOD\n"
      "set contour base\nset cntrparam linear\nset cntrparam levels discrete {}\nunset surface\n"
      "set table $contour\nsplot $grid using 1:2:3 with lines notitle\nunset table\nunset contour\n"
      "set title \"{}\\ncolour: {} (log scale); {} {:g} %\" font ',12'\n"
      "set xlabel '{}'\nset ylabel '{}'\nset cblabel '{}'\n"
      "set logscale cb\nset cbrange [{}:{}]\nset format cb '%g'\n"
      "set cbtics ({})\nset palette defined (0 '#1a9850', 1 '#fee08b', 2 '#d73027')\n"
      "set key at screen 0.5, screen 0.01 center bottom horizontal box\nset bmargin 7\nset grid front lc rgb '#888888'\n"
      "set xrange [{}:{}]\nset yrange [{}:{}]\n",
      png, grid, std::log10(s.spec.threshold_pct), title_of(s), s.spec.metric,
      any_inside ? "black line: the threshold contour" : "no point of the grid is within the threshold", s.spec.threshold_pct, label_of(ax),
      label_of(ay), metric_label(s.spec, s.closed_loop), lo, hi, log_tics(lo, hi), ex.front(), ex.back(), ey.front(),
      ey.back());
  if (logx) script += "set logscale x\nset format x '%g'\n";
  if (logy) script += "set logscale y\nset format y '%g'\n";
  std::string plots;
  if (!cells.empty()) {
    script += "$cells << EOD\n" + cells + "EOD\n";
    plots += "$cells using 1:2:3:4:5:6:7 with boxxyerror fs solid 1.0 noborder fc palette notitle";
  }
  const auto add = [&plots](const std::string& p) { plots += (plots.empty() ? "" : ", ") + p; };
  if (!hatch.empty()) {
    script += "$hatch << EOD\n" + hatch + "EOD\n";
    add("$hatch using 1:2:3:4:5:6 with boxxyerror fs transparent pattern 4 border lc rgb '#000000' lc rgb '#000000' "
        "title 'linearised loop unstable (hatched)'");
  }
  if (!failed.empty()) {
    script += "$failed << EOD\n" + failed + "EOD\n";
    add("$failed using 1:2:3:4:5:6 with boxxyerror fs solid 1.0 fc rgb '#555555' title 'nonlinear diverged / failed'");
  }
  add(fmt::format("$contour using 1:2 with lines lw 3 lc rgb '#000000' title 'threshold {:g} %'", s.spec.threshold_pct));
  add("$grid using 1:2 with points pt 7 ps 0.5 lc rgb '#222222' title 'grid points'");
  if (s.envelope && s.envelope->axes.size() == 2) {
    script += fmt::format("$base << EOD\n{} {}\nEOD\n", s.envelope->axes[0].base, s.envelope->axes[1].base);
    add("$base using 1:2 with points pt 6 ps 3 lw 3 lc rgb '#000000' title 'base point (envelope walks start here)'");
  }
  return script + "plot " + plots + "\n";
}

}  // namespace

std::string plot_study(const LinearizationStudy& study, const std::filesystem::path& png) {
  const std::string script =
      study.spec.axes.size() == 1 ? one_axis_script(study, png.string()) : two_axis_script(study, png.string());
  try {
    return render_gnuplot(script, png);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
}

}  // namespace aero::app
