#include "aero/app/lti_analysis.hpp"
#include "source_helpers.hpp"

#include "aero/app/analyze.hpp"
#include "aero/app/config.hpp"
#include "aero/app/json_number.hpp"
#include "aero/app/lti_input.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace aero::app {

namespace fs = std::filesystem;

namespace {

std::string polynomial_string(const Polynomial& p) {
  std::string out;
  for (std::size_t i = 0; i < p.size(); ++i) out += fmt::format("{}{:.10g}", i == 0 ? "" : " ", p[i]);
  return out.empty() ? "0" : out;
}

std::string complex_string(Complex z) {
  if (std::abs(z.real()) < 1e-12 * std::abs(z)) z = Complex(0.0, z.imag());  // round-off of an undamped pole
  if (z.imag() == 0.0) return fmt::format("{:.6g}", z.real());
  return fmt::format("{:.6g} {} {:.6g}j", z.real(), z.imag() < 0 ? "-" : "+", std::abs(z.imag()));
}

nlohmann::json number_list(const std::vector<double>& v) {
  nlohmann::json j = nlohmann::json::array();
  for (const double x : v) j.push_back(json_number(x));
  return j;
}

std::string list_text(const std::vector<double>& v, const char* format) {
  if (v.empty()) return "(none)";
  std::string out;
  for (const double x : v) out += (out.empty() ? "" : ", ") + fmt::format(fmt::runtime(format), x);
  return out;
}

double parse_bound(const std::string& text, const std::string& whole) {
  if (text == "inf" || text == "+inf" || text == "Inf") return kInf;
  if (text == "-inf" || text == "-Inf") return -kInf;
  std::size_t used = 0;
  double x = 0.0;
  try {
    x = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !std::isfinite(x)) {
    throw std::invalid_argument(fmt::format("--gain-range '{}': '{}' is not a number (use e.g. 0:inf or 1e-4:0.1)", whole, text));
  }
  return x;
}

}  // namespace

std::string transfer_function_text(const TransferFunction& g) {
  return fmt::format("({}) / ({})", polynomial_string(g.num), polynomial_string(g.den));
}

std::string modes_text(const ComplexVector& poles, const std::string& indent) {
  std::string out = fmt::format("{}{:<28} {:>10} {:>14} {:>14}\n", indent, "root", "damping", "wn [rad/s]", "tau [s]");
  for (const Mode& m : damp(poles)) {
    out += fmt::format("{}{:<28} {:>10.4g} {:>14.6g} {:>14.4g}\n", indent, complex_string(m.pole), m.damping_ratio,
                       m.natural_frequency_rad_per_s, m.time_constant_s);
  }
  return out;
}

nlohmann::json modes_json(const ComplexVector& poles) {
  nlohmann::json j = nlohmann::json::array();
  for (const Mode& m : damp(poles)) {
    j.push_back({{"re", m.pole.real()},
                 {"im", m.pole.imag()},
                 {"damping", json_number(m.damping_ratio)},
                 {"natural_frequency_rad_per_s", json_number(m.natural_frequency_rad_per_s)},
                 {"time_constant_s", json_number(m.time_constant_s)}});
  }
  return j;
}

nlohmann::json margins_json(const AllMargins& all) {
  const LoopMargins w = worst_margins(all);
  return {{"allmargin",
           {{"GainMargin", number_list(all.GainMargin)},
            {"GMFrequency", number_list(all.GMFrequency)},
            {"PhaseMargin", number_list(all.PhaseMargin)},
            {"PMFrequency", number_list(all.PMFrequency)},
            {"DelayMargin", number_list(all.DelayMargin)},
            {"DMFrequency", number_list(all.DMFrequency)},
            {"Stable", all.Stable}}},
          {"margin",
           {{"GainMargin", json_number(w.gain_margin)},
            {"GMFrequency", json_number(w.gm_frequency_rad_per_s)},
            {"PhaseMargin", json_number(w.phase_margin_deg)},
            {"PMFrequency", json_number(w.pm_frequency_rad_per_s)},
            {"DelayMargin", json_number(w.delay_margin_s)},
            {"DMFrequency", json_number(w.dm_frequency_rad_per_s)},
            {"Stable", w.stable}}}};
}

std::string margins_text(const AllMargins& all) {
  const LoopMargins w = worst_margins(all);
  std::string out = "allmargin (unity negative feedback):\n";
  out += fmt::format("  GainMargin  [-]     : {}\n  GMFrequency [rad/s] : {}\n", list_text(all.GainMargin, "{:.6g}"),
                     list_text(all.GMFrequency, "{:.6g}"));
  out += fmt::format("  PhaseMargin [deg]   : {}\n  PMFrequency [rad/s] : {}\n", list_text(all.PhaseMargin, "{:.6g}"),
                     list_text(all.PMFrequency, "{:.6g}"));
  out += fmt::format("  DelayMargin [s]     : {}\n  DMFrequency [rad/s] : {}\n", list_text(all.DelayMargin, "{:.6g}"),
                     list_text(all.DMFrequency, "{:.6g}"));
  out += fmt::format("  Stable              : {}\n", all.Stable ? 1 : 0);
  out += fmt::format(
      "margin (worst): Gm = {:.6g} ({:.4g} dB) at Wcg = {:.6g} rad/s, Pm = {:.6g} deg at Wcp = {:.6g} rad/s, "
      "Dm = {:.6g} s at {:.6g} rad/s\n",
      w.gain_margin, 20.0 * std::log10(w.gain_margin), w.gm_frequency_rad_per_s, w.phase_margin_deg,
      w.pm_frequency_rad_per_s, w.delay_margin_s, w.dm_frequency_rad_per_s);
  return out;
}

nlohmann::json intervals_json(const std::vector<GainInterval>& intervals) {
  nlohmann::json j = nlohmann::json::array();
  for (const GainInterval& i : intervals) {
    j.push_back({json_number(i.low), std::isinf(i.high) ? nlohmann::json(nullptr) : nlohmann::json(i.high)});
  }
  return j;
}

std::string intervals_text(const std::vector<GainInterval>& intervals) {
  if (intervals.empty()) return "(none: unstable for every gain in the range)";
  std::string out;
  for (const GainInterval& i : intervals) out += fmt::format("{}({:.9g}, {:.9g})", out.empty() ? "" : " U ", i.low, i.high);
  return out;
}

std::pair<double, double> parse_gain_range(const std::string& text) {
  const auto colon = text.find(':');
  if (colon == std::string::npos) {
    throw std::invalid_argument(fmt::format("--gain-range '{}': expected LOW:HIGH, e.g. 0:inf or 1e-4:0.1", text));
  }
  const double low = parse_bound(text.substr(0, colon), text);
  const double high = parse_bound(text.substr(colon + 1), text);
  if (!(low < high)) {
    throw std::invalid_argument(fmt::format("--gain-range '{}': the range is empty (need LOW < HIGH)", text));
  }
  return {low, high};
}

std::vector<double> plot_frequencies(const TransferFunction& loop, std::optional<double> w_min,
                                     std::optional<double> w_max, int points, const AllMargins& margins) {
  std::vector<double> w;
  if (w_min || w_max) {
    if (!w_min || !w_max) throw std::invalid_argument("--w-min and --w-max go together (both, or neither for the automatic grid)");
    w = log_frequency_grid(*w_min, *w_max, points);
  } else {
    w = frequency_grid(loop);
  }
  const double lo = w.front(), hi = w.back();
  for (const auto* list : {&margins.GMFrequency, &margins.PMFrequency}) {
    for (const double x : *list) {
      if (x >= lo && x <= hi) w.push_back(x);
    }
  }
  std::sort(w.begin(), w.end());
  w.erase(std::unique(w.begin(), w.end()), w.end());
  return w;
}

std::pair<double, double> locus_span(const TransferFunction& loop, double low, double high) {
  double largest = characteristic_gain(loop);
  for (const AxisCrossing& c : imaginary_axis_crossings(loop)) {
    if (std::isfinite(c.gain)) largest = std::max(largest, std::abs(c.gain));
  }
  return {std::isinf(low) ? -100.0 * largest : low, std::isinf(high) ? 100.0 * largest : high};
}

}  // namespace aero::app

namespace aero::app {

namespace {

/// What a subcommand analyses: L itself, and the loop whose gain K the root locus varies.
struct Subject {
  TransferFunction loop;      ///< L (at the configured gain with --loop).
  TransferFunction per_gain;  ///< L/K with --loop (K = controller.gain), else L (K multiplies L).
  std::string label;
  std::string gain_name;      ///< "K" or "controller.gain".
  std::optional<double> configured_gain;
};

nlohmann::json tf_json(const TransferFunction& g) { return {{"num", g.num}, {"den", g.den}}; }

}  // namespace

void LtiAnalysisCommands::add_common(CLI::App* sub, bool files) {
  sub->add_option("--num", o_.num, "numerator of L(s), highest power first (\"b0 b1 ...\" or b0,b1,...)");
  sub->add_option("--den", o_.den, "denominator of L(s), highest power first");
  sub->add_flag("--loop", o_.loop, "analyse the configured loop L = H*C*G at its operating point instead");
  o_.config.add_to(sub, "with --loop: ");
  sub->add_flag("--json", o_.json, "print JSON (MATLAB's field names; NaN as null, Inf as \"Inf\")");
  if (files) sub->add_option("-o,--output", o_.out_dir, "output directory for the CSV and PNG")->capture_default_str();
}

void LtiAnalysisCommands::add_to(CLI::App& lti) {
  margin_ = lti.add_subcommand("margin", "all gain, phase and delay margins of L (MATLAB allmargin) and the worst ones (margin)");
  add_common(margin_, false);
  bode_ = lti.add_subcommand("bode", "Bode plot of L with the margins marked: bode.csv, bode.png");
  nyquist_ = lti.add_subcommand("nyquist", "Nyquist plot of L with the encirclements of -1: nyquist.csv, nyquist.png");
  for (CLI::App* sub : {bode_, nyquist_}) {
    add_common(sub, true);
    sub->add_option("--w-min", o_.w_min, "lowest frequency [rad/s] (with --w-max; default: automatic grid)");
    sub->add_option("--w-max", o_.w_max, "highest frequency [rad/s]");
    sub->add_option("--points", o_.points, "number of log-spaced frequencies with --w-min/--w-max")->capture_default_str();
  }
  rlocus_ = lti.add_subcommand("rlocus", "root locus of 1 + K*L(s) = 0 and the exact stable gain intervals: rlocus.csv, rlocus.png");
  add_common(rlocus_, true);
  rlocus_->add_option("--gain-range", o_.gain_range, "gains LOW:HIGH for the intervals and the plot (inf allowed)")
      ->capture_default_str();
  rlocus_->add_option("--at-gain", o_.at_gain, "closed-loop poles, damping and frequencies at this gain");
}

bool LtiAnalysisCommands::selected() const {
  return (margin_ && *margin_) || (bode_ && *bode_) || (nyquist_ && *nyquist_) || (rlocus_ && *rlocus_);
}

int LtiAnalysisCommands::run() const {
  if (*margin_) return run_margin();
  if (*bode_) return run_bode();
  if (*nyquist_) return run_nyquist();
  return run_rlocus();
}

namespace {

Subject make_subject(bool loop, const std::string& num, const std::string& den, const ConfigOptions& config) {
  if (loop) {
    if (!num.empty() || !den.empty()) throw std::invalid_argument("give either --num/--den or --loop, not both");
    const ConfiguredLoop c = configured_loop(config.load());
    return {c.loop, c.loop_per_gain,
            fmt::format("configured {} loop L = H*C*G, controller.gain = {:g}", c.controller_type, c.gain),
            "controller.gain", c.gain};
  }
  if (!config.empty()) throw std::invalid_argument("-c/--set apply to --loop only");
  if (num.empty() || den.empty()) throw std::invalid_argument("give --num and --den (the loop L(s)), or --loop");
  const TransferFunction g{parse_coefficients("--num", num), parse_coefficients("--den", den)};
  require_proper_loop(g, fmt::format("--num '{}' --den '{}'", num, den));
  return {g, g, fmt::format("L(s) = {}", transfer_function_text(g)), "K", std::nullopt};
}

void check_points(int points) {
  if (points < 2) throw std::invalid_argument(fmt::format("--points {}: need at least 2", points));
}

}  // namespace

int LtiAnalysisCommands::run_margin() const {
  const Subject s = make_subject(o_.loop, o_.num, o_.den, o_.config);
  const AllMargins m = allmargin(s.loop);
  if (o_.json) {
    nlohmann::json j = margins_json(m);
    j["transfer_function"] = tf_json(s.loop);
    std::cout << j.dump(2) << '\n';
  } else {
    std::cout << s.label << "\n" << margins_text(m);
  }
  return 0;
}

int LtiAnalysisCommands::run_bode() const {
  check_points(o_.points);
  const Subject s = make_subject(o_.loop, o_.num, o_.den, o_.config);
  const AllMargins m = allmargin(s.loop);
  const std::vector<double> w = plot_frequencies(s.loop, o_.w_min, o_.w_max, o_.points, m);
  OutputFileSet files(o_.out_dir);
  const std::string problem = write_bode(files, s.loop, w, m, "Bode diagram of " + s.label);
  files.commit();
  if (o_.json) {
    std::cout << margins_json(m).dump(2) << '\n';
  } else {
    std::cout << s.label << "\n" << margins_text(m);
    std::cout << fmt::format("Wrote {0}/bode.csv{1}\n", files.directory().string(),
                             problem.empty() ? fmt::format(", {}/bode.png", files.directory().string())
                                             : fmt::format(" (no bode.png: {})", problem));
  }
  return 0;
}

int LtiAnalysisCommands::run_nyquist() const {
  check_points(o_.points);
  const Subject s = make_subject(o_.loop, o_.num, o_.den, o_.config);
  const AllMargins m = allmargin(s.loop);
  const NyquistCount n = nyquist_count(s.loop);
  const std::vector<double> w = plot_frequencies(s.loop, o_.w_min, o_.w_max, o_.points, m);
  OutputFileSet files(o_.out_dir);
  const std::string problem = write_nyquist(files, s.loop, w, n, "Nyquist diagram of " + s.label);
  files.commit();
  nlohmann::json j = {{"encirclements", n.encirclements ? nlohmann::json(*n.encirclements) : nlohmann::json(nullptr)},
                      {"open_loop_rhp_poles", n.open_loop_rhp_poles},
                      {"closed_loop_rhp_poles", n.closed_loop_rhp_poles},
                      {"Stable", m.Stable}};
  if (o_.json) {
    std::cout << j.dump(2) << '\n';
  } else {
    std::cout << s.label << "\n"
              << fmt::format("Nyquist: N = {} clockwise encirclements of -1, P = {} open-loop RHP poles, Z = N + P = {} "
                             "closed-loop RHP poles\n",
                             n.encirclements ? fmt::format("{}", *n.encirclements) : std::string("undefined (through -1)"),
                             n.open_loop_rhp_poles, n.closed_loop_rhp_poles)
              << fmt::format("Wrote {0}/nyquist.csv{1}\n", files.directory().string(),
                             problem.empty() ? fmt::format(", {}/nyquist.png", files.directory().string())
                                             : fmt::format(" (no nyquist.png: {})", problem));
  }
  return 0;
}

int LtiAnalysisCommands::run_rlocus() const {
  const auto [low, high] = parse_gain_range(o_.gain_range);
  if (o_.at_gain && !std::isfinite(*o_.at_gain)) throw std::invalid_argument(fmt::format("--at-gain {}: must be finite", *o_.at_gain));
  const Subject s = make_subject(o_.loop, o_.num, o_.den, o_.config);
  const std::vector<GainInterval> intervals = stable_gain_intervals(s.per_gain, low, high);
  const std::vector<AxisCrossing> crossings = imaginary_axis_crossings(s.per_gain);
  const auto [k0, k1] = locus_span(s.per_gain, low, high);
  const RootLocus locus = root_locus(s.per_gain, k0, k1);
  const std::optional<double> marked = o_.at_gain ? o_.at_gain : s.configured_gain;
  const ComplexVector poles = marked ? closed_loop_poles(s.per_gain, *marked) : ComplexVector{};
  OutputFileSet files(o_.out_dir);
  const std::string title = fmt::format("Root locus of 1 + {}*L(s) = 0, {} from {:.4g} to {:.4g}; stable for {} in {}",
                                        s.gain_name, s.gain_name, k0, k1, s.gain_name, intervals_text(intervals));
  const std::string problem = write_rlocus(files, locus, crossings, poles, marked ? fmt::format("{} = {:.4g}", s.gain_name, *marked) : s.gain_name, title);
  files.commit();
  nlohmann::json j = {{"gain", s.gain_name}, {"stable_gain_intervals", intervals_json(intervals)}};
  j["imaginary_axis_crossings"] = nlohmann::json::array();
  for (const AxisCrossing& c : crossings) j["imaginary_axis_crossings"].push_back({{"gain", c.gain}, {"omega_rad_per_s", json_number(c.omega_rad_per_s)}});
  if (marked) j["at_gain"] = {{"gain", *marked}, {"poles", modes_json(poles)}, {"stable", is_hurwitz(poly_from_roots(poles))}};
  if (o_.json) {
    std::cout << j.dump(2) << '\n';
    return 0;
  }
  std::cout << s.label << "\n" << fmt::format("Stable gain intervals of {} within {}: {}\n", s.gain_name, o_.gain_range, intervals_text(intervals));
  std::cout << "Imaginary-axis crossings (gain, frequency [rad/s]):\n";
  for (const AxisCrossing& c : crossings) std::cout << fmt::format("  {:>16.9g}  {:.9g}\n", c.gain, c.omega_rad_per_s);
  if (marked) std::cout << fmt::format("Closed-loop poles at {} = {:g} ({}):\n", s.gain_name, *marked, j["at_gain"]["stable"].get<bool>() ? "stable" : "NOT stable") << modes_text(poles);
  std::cout << fmt::format("Wrote {0}/rlocus.csv{1}\n", files.directory().string(),
                           problem.empty() ? fmt::format(", {}/rlocus.png", files.directory().string())
                                           : fmt::format(" (no rlocus.png: {})", problem));
  return 0;
}

}  // namespace aero::app
