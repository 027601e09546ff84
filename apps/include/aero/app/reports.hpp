// What the driver prints and writes: the trim point, the linearisation and the simulation
// summary, each as human-readable text and as JSON (the same numbers), plus the time-series CSV.
#pragma once

#include "aero/app/config.hpp"
#include "aero/app/scenario.hpp"
#include "aero/core/linearize.hpp"
#include "aero/models/seed_plant.hpp"
#include "aero/models/traction_capacity.hpp"

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace aero::app {

[[nodiscard]] std::string trim_text(const Config& config, const models::VehicleTrim& trim);
[[nodiscard]] nlohmann::json trim_json(const Config& config, const models::VehicleTrim& trim);

/// What `activeaero trim` reports of the traction capacity (models/traction_capacity.hpp): the
/// envelope at vehicle.speed_m_per_s and, when the car brakes (vehicle.speed_profile = "braking"),
/// the speeds down to which no-loss (0 N) and half-capacity demands stay deliverable.
/// When the car has no steady-state envelope at its trim (the trim angle outside the stops with
/// the stops off, or a trim the motor cannot hold), `capacity` is empty and `unavailable` says why.
struct CapacityReport {
  std::optional<models::TractionEnvelope> capacity;
  std::string unavailable;                               ///< The models' message when capacity is empty.
  std::optional<models::DemandSpeedRange> braking_zero;  ///< Demand 0 N: where the room runs out.
  std::optional<models::DemandSpeedRange> braking_half;  ///< Demand = half the capacity at v.
};
[[nodiscard]] CapacityReport make_capacity_report(const Config& config);
[[nodiscard]] std::string capacity_text(const CapacityReport& report);
[[nodiscard]] nlohmann::json capacity_json(const CapacityReport& report);

/// `activeaero trim`: the trim point, then the traction capacity (text); as JSON, trim_json with
/// a "capacity" object (capacity_json). The Python module's trim() returns the JSON.
[[nodiscard]] std::string trim_report_text(const Config& config);
[[nodiscard]] nlohmann::json trim_report_json(const Config& config);

/// True when every extension is off, so the plant is the seed plant and its closed form applies.
[[nodiscard]] bool is_seed_plant(const models::VehiclePlantParameters& p);

/// The linearisation about the trim point and the closed-form seed transfer function beside it;
/// in closed loop also the controller, the loop T(s) = F·C·G/(1 + H·C·G) and its poles.
struct LinearizationReport {
  models::VehicleTrim trim;
  Linearization linearization;
  TransferFunction transfer_function;  ///< ΔF_f/τ̃ from the numerical linearisation, monic.
  std::optional<models::SeedClosedForm> closed_form;  ///< Only for the seed plant (all extensions off).
  std::string controller_type;
  std::optional<TransferFunction> controller;   ///< C(s)
  std::optional<TransferFunction> closed_loop;  ///< T(s) including the prefilter F.
  double prefilter{1.0};
  double feedback_gain{1.0};
};
[[nodiscard]] LinearizationReport make_linearization_report(const Config& config);
[[nodiscard]] std::string linearization_text(const LinearizationReport& report);
[[nodiscard]] nlohmann::json linearization_json(const LinearizationReport& report);

/// CSV column name of a signal for a plant: nonlinear keeps the plain name (traction becomes
/// traction_nonlinear_N), linear inserts "_linear" before the unit.
[[nodiscard]] std::string column_name(const SignalInfo& signal, const std::string& plant);

/// The columns of timeseries.csv in order, each (name with unit, values on the output grid): t_s,
/// in closed loop demand_N, then every signal of every run (column_name). timeseries_csv writes
/// these; the Python module's DataFrame holds them.
[[nodiscard]] std::vector<std::pair<std::string, std::vector<double>>> timeseries_columns(const ScenarioResult& result);
/// Time series with a header row naming each column and its unit (shortest round-trip numbers).
[[nodiscard]] std::string timeseries_csv(const ScenarioResult& result);
/// Machine-readable summary: config echo, trim, per-plant statistics and step metrics, deviation,
/// versions. Holds no wall-clock times, so the same input gives a bit-identical file.
[[nodiscard]] nlohmann::json simulation_json(const Config& config, const ScenarioResult& result);
[[nodiscard]] std::string simulation_text(const Config& config, const ScenarioResult& result);

/// Closed loop: whether the demand step is within what the flap can hold at steady state
/// (models::traction_envelope at the nominal speed; when braking, models::demand_speed_range down
/// to the floor speed). A demand beyond is flagged, with the number and what limits it, never
/// silently attempted: `deliverable` false and `message` says why; `message` also says when the
/// capacity cannot be computed.
struct DemandCheck {
  bool deliverable{true};
  double capacity_N{0.0};  ///< The largest additional traction at the nominal speed [N].
  std::string message;     ///< Empty when deliverable throughout.
};
[[nodiscard]] DemandCheck check_demand(const Config& config);
/// One "warning:" line per physical-range violation of each run (empty when there are none);
/// part of simulation_text.
[[nodiscard]] std::string warnings_text(const ScenarioResult& result);
/// A run's status: "diverged" when a violation left the model's validity, else "ok".
[[nodiscard]] std::string run_status(const RunSummary& summary);
/// The warnings of every run as summary.json's `warnings` (plant, signal, condition, first time, value, limit, ...).
[[nodiscard]] nlohmann::json warnings_json(const ScenarioResult& result);

/// StepInfo with MATLAB's field names, values through json_number (json_number.hpp): an undefined
/// (NaN) metric is null, an unbounded one (Peak of an unstable model) the string "Inf".
[[nodiscard]] nlohmann::json stepinfo_json(const StepInfo& info);

/// activeaero and library versions.
[[nodiscard]] nlohmann::json versions_json();

}  // namespace aero::app
