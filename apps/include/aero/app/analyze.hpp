// `activeaero analyze`: the configured loop linearised at its operating point and analysed as a
// controls engineer would in MATLAB — G, C, L = H·C·G, S = 1/(1 + L), T = F·C·G/(1 + H·C·G); poles
// with damping; allmargin of L; Nyquist count; the stable interval of controller.gain with the
// configured value's place in it; stepinfo of T; Bode, Nyquist and root-locus plots of L.
#pragma once

#include "aero/app/config.hpp"
#include "aero/app/config_options.hpp"
#include "aero/core/discretize.hpp"
#include "aero/core/frequency_response.hpp"
#include "aero/core/root_locus.hpp"
#include "aero/core/step_metrics.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

namespace aero::app {

/// The configured loop at the trim point. Throws ConfigError for an open-loop configuration
/// (controller.type = "none") and whatever make_setup throws.
struct ConfiguredLoop {
  std::string controller_type;
  double gain{0.0};               ///< controller.gain K [N·m/N].
  double prefilter{1.0};          ///< F (resolved).
  double feedback_gain{1.0};      ///< H.
  TransferFunction plant;         ///< G = ΔF_f/τ̃ [N per N·m], from the numerical linearisation.
  TransferFunction controller;    ///< C(s) at K.
  TransferFunction loop;          ///< L = H·C·G.
  TransferFunction loop_per_gain; ///< L/K: H·C·G with K = 1, so 1 + K·(L/K) is the locus in K.
  TransferFunction sensitivity;   ///< S = 1/(1 + L).
  TransferFunction closed_loop;   ///< T = F·C·G/(1 + H·C·G).
};
[[nodiscard]] ConfiguredLoop configured_loop(const Config& config);

/// Everything `analyze` reports.
/// The loop with the controller sampled (controller.sample_time_s > 0): the eigenvalues of the
/// discrete loop at the sample instants (sampled_loop_matrix: G by ZOH, C by c2d).
struct SampledLoopStability {
  double sample_time_s{0.0};                           ///< T [s].
  Discretization discretization{Discretization::kZoh};
  double spectral_radius{0.0};                         ///< ρ, the largest |eigenvalue|; < 1: stable.
  double growth_rate_per_s{0.0};                       ///< σ = ln ρ / T of the slowest mode [1/s].
};

struct LoopAnalysis {
  ConfiguredLoop loop;
  std::optional<SampledLoopStability> sampled;  ///< With controller.sample_time_s > 0.
  AllMargins margins;
  NyquistCount nyquist;
  std::vector<AxisCrossing> crossings;        ///< Of 1 + K·(L/K) over K = controller.gain.
  std::vector<GainInterval> stable_intervals; ///< Of controller.gain in (0, ∞).
  StepInfo step;                              ///< stepinfo(T).
};
[[nodiscard]] LoopAnalysis analyze_loop(const Config& config);
[[nodiscard]] std::string analysis_text(const LoopAnalysis& a);
[[nodiscard]] nlohmann::json analysis_json(const LoopAnalysis& a);

/// The `analyze` subcommand.
class AnalyzeCommand : public ConfiguredCommand {
 public:
  void add_to(CLI::App& app);
  int run() const;

 private:
  std::string out_dir_ = "out/analyze";
  bool json_ = false;
};

}  // namespace aero::app
