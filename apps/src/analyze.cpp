#include "aero/app/analyze.hpp"

#include "aero/app/json_number.hpp"
#include "aero/app/lti_analysis.hpp"
#include "aero/app/output_files.hpp"
#include "aero/app/reports.hpp"

#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <limits>

namespace aero::app {

namespace {

TransferFunction scaled_series(const TransferFunction& a, const TransferFunction& b, double factor) {
  TransferFunction g = series(a, b);
  for (double& c : g.num) c *= factor;
  return g.normalized();
}

nlohmann::json tf_json_with_text(const TransferFunction& g) {
  return {{"num", g.num}, {"den", g.den}, {"text", transfer_function_text(g)}};
}

/// The stable interval that holds K, if any.
const GainInterval* interval_of(const std::vector<GainInterval>& intervals, double k) {
  for (const GainInterval& i : intervals) {
    if (k > i.low && k < i.high) return &i;
  }
  return nullptr;
}

std::string gain_place_text(const LoopAnalysis& a) {
  const double k = a.loop.gain;
  const GainInterval* i = interval_of(a.stable_intervals, k);
  if (i == nullptr) {
    return fmt::format("  configured controller.gain = {:.6g} is OUTSIDE every stable interval: the linear loop is unstable\n", k);
  }
  const std::string up = std::isinf(i->high) ? std::string("grow without bound")
                                              : fmt::format("grow by {:.4g}x ({:.3g} dB)", i->high / k, 20.0 * std::log10(i->high / k));
  const std::string down = i->low > 0.0 ? fmt::format("shrink by {:.4g}x ({:.3g} dB)", k / i->low, 20.0 * std::log10(k / i->low))
                                        : std::string("shrink to any positive value");
  return fmt::format("  configured controller.gain = {:.6g} lies in ({:.6g}, {:.6g}): it may {} and {} before the loop goes "
                     "unstable\n", k, i->low, i->high, up, down);
}

/// ρ and σ of the loop with C sampled as configured (realisations of G and C: the eigenvalues do
/// not depend on which).
SampledLoopStability sampled_stability(const ConfiguredLoop& c, const ControllerConfig& controller) {
  SampledLoopStability s;
  s.sample_time_s = controller.sample_time_s;
  s.discretization = controller.discretization;
  const DiscreteStateSpace cd =
      c2d(to_state_space(c.controller), s.sample_time_s, s.discretization, controller.prewarp_rad_per_s);
  s.spectral_radius = largest_eigenvalue_modulus(sampled_loop_matrix(to_state_space(c.plant), cd, c.feedback_gain));
  s.growth_rate_per_s = std::log(s.spectral_radius) / s.sample_time_s;
  return s;
}

std::string sampled_text(const SampledLoopStability& s) {
  return fmt::format("Sampled loop (controller as discrete-time code, {} at T = {:.6g} s, {:.6g} Hz; margins above are the "
                     "continuous loop's): spectral radius {:.12f}, slowest mode sigma = ln(rho)/T = {:.4g} 1/s: {}\n",
                     to_string(s.discretization), s.sample_time_s, 1.0 / s.sample_time_s, s.spectral_radius,
                     s.growth_rate_per_s, s.spectral_radius < 1.0 ? "stable" : "UNSTABLE");
}

}  // namespace

ConfiguredLoop configured_loop(const Config& config) {
  if (config.controller.type == ControllerType::kNone) {
    throw ConfigError("controller.type = \"none\": there is no loop to analyse; choose pid, pid-pd, notch or double-notch");
  }
  const LinearizationReport r = make_linearization_report(config);
  Config unit = config;  // the same controller with K = 1 (the prefilter does not enter L)
  unit.controller.gain = 1.0;
  unit.controller.prefilter = 1.0;
  const LinearizationReport r1 = make_linearization_report(unit);
  ConfiguredLoop c;
  c.controller_type = r.controller_type;
  c.gain = config.controller.gain;
  c.prefilter = r.prefilter;
  c.feedback_gain = r.feedback_gain;
  c.plant = r.transfer_function;
  c.controller = *r.controller;
  c.loop = scaled_series(c.controller, c.plant, c.feedback_gain);
  c.loop_per_gain = scaled_series(*r1.controller, r1.transfer_function, c.feedback_gain);
  c.sensitivity = TransferFunction{c.loop.den, poly_add(c.loop.den, c.loop.num)}.normalized();
  c.closed_loop = *r.closed_loop;
  return c;
}

LoopAnalysis analyze_loop(const Config& config) {
  LoopAnalysis a;
  a.loop = configured_loop(config);
  a.margins = allmargin(a.loop.loop);
  a.nyquist = nyquist_count(a.loop.loop);
  a.crossings = imaginary_axis_crossings(a.loop.loop_per_gain);
  a.stable_intervals = stable_gain_intervals(a.loop.loop_per_gain, 0.0);
  a.step = stepinfo(a.loop.closed_loop);
  if (config.controller.sample_time_s > 0.0) a.sampled = sampled_stability(a.loop, config.controller);
  return a;
}

std::string analysis_text(const LoopAnalysis& a) {
  const ConfiguredLoop& c = a.loop;
  std::string out = fmt::format(
      "Configured loop at the operating point: {} controller, controller.gain K = {:.6g} N*m/N, H = {:.6g}, F = {:.6g}\n",
      c.controller_type, c.gain, c.feedback_gain, c.prefilter);
  out += fmt::format("  G(s) = dF_f/tau~ [N per N*m] = {}\n", transfer_function_text(c.plant));
  out += fmt::format("  C(s) [N*m per N]            = {}\n", transfer_function_text(c.controller));
  out += fmt::format("  L(s) = H*C*G                = {}\n", transfer_function_text(c.loop));
  out += fmt::format("  S(s) = 1/(1 + L)            = {}\n", transfer_function_text(c.sensitivity));
  out += fmt::format("  T(s) = F*C*G/(1 + H*C*G)    = {}\n", transfer_function_text(c.closed_loop));
  out += "Open-loop poles (of L):\n" + modes_text(c.loop.poles());
  out += "Open-loop zeros (of L):\n" + modes_text(c.loop.zeros());
  out += "Closed-loop poles (of T):\n" + modes_text(c.closed_loop.poles());
  out += margins_text(a.margins);
  out += fmt::format("Nyquist: N = {} clockwise encirclements of -1, P = {}, Z = N + P = {} closed-loop RHP poles\n",
                     a.nyquist.encirclements ? fmt::format("{}", *a.nyquist.encirclements) : std::string("undefined"),
                     a.nyquist.open_loop_rhp_poles, a.nyquist.closed_loop_rhp_poles);
  out += fmt::format("Stable intervals of controller.gain in (0, inf): {}\n", intervals_text(a.stable_intervals));
  out += gain_place_text(a);
  out += "Step response of T (linear loop, MATLAB stepinfo):\n" + format_stepinfo(a.step, true);
  if (a.sampled) out += sampled_text(*a.sampled);
  return out;
}

nlohmann::json analysis_json(const LoopAnalysis& a) {
  const ConfiguredLoop& c = a.loop;
  nlohmann::json j;
  j["controller"] = {{"type", c.controller_type}, {"gain", c.gain}, {"prefilter", c.prefilter}, {"feedback_gain", c.feedback_gain}};
  j["transfer_functions"] = {{"G", tf_json_with_text(c.plant)}, {"C", tf_json_with_text(c.controller)},
                             {"L", tf_json_with_text(c.loop)}, {"S", tf_json_with_text(c.sensitivity)},
                             {"T", tf_json_with_text(c.closed_loop)}};
  j["open_loop_poles"] = modes_json(c.loop.poles());
  j["closed_loop_poles"] = modes_json(c.closed_loop.poles());
  j["margins"] = margins_json(a.margins);
  j["nyquist"] = {{"encirclements", a.nyquist.encirclements ? nlohmann::json(*a.nyquist.encirclements) : nlohmann::json(nullptr)},
                  {"open_loop_rhp_poles", a.nyquist.open_loop_rhp_poles},
                  {"closed_loop_rhp_poles", a.nyquist.closed_loop_rhp_poles}};
  j["imaginary_axis_crossings"] = nlohmann::json::array();
  for (const AxisCrossing& x : a.crossings) {
    j["imaginary_axis_crossings"].push_back({{"gain", x.gain}, {"omega_rad_per_s", json_number(x.omega_rad_per_s)}});
  }
  j["stable_gain_intervals"] = intervals_json(a.stable_intervals);
  const GainInterval* i = interval_of(a.stable_intervals, c.gain);
  j["configured_gain_interval"] = i ? intervals_json({*i})[0] : nlohmann::json(nullptr);
  j["stepinfo"] = stepinfo_json(a.step);
  if (a.sampled) {
    j["sampled"] = {{"sample_time_s", a.sampled->sample_time_s},
                    {"discretization", to_string(a.sampled->discretization)},
                    {"spectral_radius", a.sampled->spectral_radius},
                    {"growth_rate_per_s", json_number(a.sampled->growth_rate_per_s)},
                    {"stable", a.sampled->spectral_radius < 1.0}};
  }
  return j;
}

void AnalyzeCommand::add_to(CLI::App& app) {
  cmd_ = app.add_subcommand("analyze", "the configured loop at its operating point: G, C, L, S, T, poles, margins, "
                                       "stable gain interval, step metrics, Bode/Nyquist/root-locus plots");
  config_.add_to(cmd_);
  cmd_->add_option("-o,--output", out_dir_, "output directory for analysis.json and the plots")->capture_default_str();
  cmd_->add_flag("--json", json_, "print analysis.json to stdout");
}

int AnalyzeCommand::run() const {
  const Config config = config_.load();
  const LoopAnalysis a = analyze_loop(config);
  const ConfiguredLoop& c = a.loop;
  const std::string what = fmt::format("{} loop L = H*C*G at K = {:.6g}", c.controller_type, c.gain);
  const std::vector<double> w = plot_frequencies(c.loop, std::nullopt, std::nullopt, 0, a.margins);
  const auto [k0, k1] = locus_span(c.loop_per_gain, 0.0, std::numeric_limits<double>::infinity());
  OutputFileSet files(out_dir_);
  const nlohmann::json j = analysis_json(a);
  files.write("analysis.json", j.dump(2) + "\n");
  std::string problems;
  problems += write_bode(files, c.loop, w, a.margins, "Bode diagram of the " + what);
  problems += write_nyquist(files, c.loop, w, a.nyquist, "Nyquist diagram of the " + what);
  problems += write_rlocus(files, root_locus(c.loop_per_gain, k0, k1), a.crossings, c.closed_loop.poles(),
                           fmt::format("controller.gain = {:.4g}", c.gain),
                           fmt::format("Root locus over controller.gain ({} loop); stable for {}", c.controller_type,
                                       intervals_text(a.stable_intervals)));
  files.commit();
  if (json_) {
    std::cout << j.dump(2) << '\n';
    return 0;
  }
  std::cout << analysis_text(a);
  std::cout << fmt::format("Wrote {0}/analysis.json, {0}/bode.csv, {0}/nyquist.csv, {0}/rlocus.csv{1}\n",
                           files.directory().string(),
                           problems.empty() ? fmt::format(" and their PNGs") : " (plots: " + problems + ")");
  return 0;
}

}  // namespace aero::app
