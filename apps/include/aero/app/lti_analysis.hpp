// Classical loop analysis for the driver: `activeaero lti margin|bode|nyquist|rlocus` on a
// transfer function (--num/--den) or on the configured loop (--loop), and the pieces
// `activeaero analyze` (analyze.hpp) reuses: margins and gain intervals as text and JSON, and the
// Bode, Nyquist and root-locus CSV + PNG files (gnuplot pngcairo), staged in an OutputFileSet.
#pragma once

#include "aero/app/config_options.hpp"
#include "aero/app/output_files.hpp"
#include "aero/core/frequency_response.hpp"
#include "aero/core/root_locus.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

namespace aero::app {

/// "(num) / (den)" with coefficients to 10 significant digits.
[[nodiscard]] std::string transfer_function_text(const TransferFunction& g);
/// Poles with MATLAB damp's columns: pole, damping, natural frequency [rad/s], time constant [s].
[[nodiscard]] std::string modes_text(const ComplexVector& poles, const std::string& indent = "  ");
[[nodiscard]] nlohmann::json modes_json(const ComplexVector& poles);

/// {"allmargin": {GainMargin: [...], GMFrequency, PhaseMargin, PMFrequency, DelayMargin, DMFrequency,
/// Stable}, "margin": {the same names, the worst ones as scalars}}; Inf as "Inf", NaN as null.
[[nodiscard]] nlohmann::json margins_json(const AllMargins& all);
[[nodiscard]] std::string margins_text(const AllMargins& all);
/// [[low, high], …] with high null when unbounded (low "-Inf" when unbounded below).
[[nodiscard]] nlohmann::json intervals_json(const std::vector<GainInterval>& intervals);
[[nodiscard]] std::string intervals_text(const std::vector<GainInterval>& intervals);

/// "a:b" (each a number, b may be inf, a may be -inf) → [a, b]; throws std::invalid_argument naming
/// --gain-range and the text when malformed or empty (a ≥ b).
[[nodiscard]] std::pair<double, double> parse_gain_range(const std::string& text);

/// The frequencies for a plot: --w-min/--w-max/--points when given (both bounds together), else
/// frequency_grid(L); the crossover frequencies are added so the markers sit on the curve.
[[nodiscard]] std::vector<double> plot_frequencies(const TransferFunction& loop, std::optional<double> w_min,
                                                   std::optional<double> w_max, int points, const AllMargins& margins);

/// The gain span drawn when the range is unbounded: 100× the largest |crossing gain| (or K_c).
[[nodiscard]] std::pair<double, double> locus_span(const TransferFunction& loop, double low, double high);

/// Stage bode.csv/.png, nyquist.csv/.png, rlocus.csv/.png in `files` (the root locus with
/// `marked_poles`, e.g. the closed-loop poles at the configured gain, drawn as filled dots). Each returns "" or why the PNG
/// is missing (gnuplot absent or failed); CSV errors throw.
std::string write_bode(OutputFileSet& files, const TransferFunction& loop, const std::vector<double>& omega,
                       const AllMargins& margins, const std::string& title);
std::string write_nyquist(OutputFileSet& files, const TransferFunction& loop, const std::vector<double>& omega,
                          const NyquistCount& count, const std::string& title);
std::string write_rlocus(OutputFileSet& files, const RootLocus& locus, const std::vector<AxisCrossing>& crossings,
                         const ComplexVector& marked_poles, const std::string& gain_name, const std::string& title);

/// The four `lti` analysis subcommands: their options, and running the one that was given.
class LtiAnalysisCommands {
 public:
  /// Registers margin, bode, nyquist and rlocus under `lti`.
  void add_to(CLI::App& lti);
  [[nodiscard]] bool selected() const;
  /// Runs the selected subcommand; returns the exit code; throws what the library throws.
  int run() const;

 private:
  struct Options {
    std::string num, den;
    ConfigOptions config;
    bool loop = false;
    bool json = false;
    std::string out_dir = "out/lti";
    std::optional<double> w_min, w_max;
    int points = 500;
    std::string gain_range = "0:inf";
    std::optional<double> at_gain;
  };
  Options o_;
  CLI::App* margin_ = nullptr;
  CLI::App* bode_ = nullptr;
  CLI::App* nyquist_ = nullptr;
  CLI::App* rlocus_ = nullptr;

  void add_common(CLI::App* sub, bool files);
  int run_margin() const;
  int run_bode() const;
  int run_nyquist() const;
  int run_rlocus() const;
};

}  // namespace aero::app
