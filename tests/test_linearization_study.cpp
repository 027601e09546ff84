// study linearization (apps/linearization_study.hpp): the study's self-checks against theory and
// against independent computations, thread-count and shard independence, journal round trips.
#include "aero/app/analyze.hpp"
#include "aero/app/config.hpp"
#include "aero/app/linearization_study.hpp"
#include "aero/app/scenario.hpp"
#include "aero/app/study_journal.hpp"
#include "aero/core/closed_loop.hpp"
#include "aero/core/controllers.hpp"
#include "aero/core/root_locus.hpp"
#include "aero/models/seed_plant.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

using namespace aero;
using namespace aero::app;
namespace fs = std::filesystem;

namespace {

/// Short runs keep the suite fast: 1 s covers the report design's 0.6 s settling.
const std::vector<std::string> kShort = {"scenario.t_end_s=1.0"};
/// Shorter still where only equality between runs is checked, not a number.
const std::vector<std::string> kShorter = {"scenario.t_end_s=0.4"};

LinearizationStudy run_study(const std::vector<std::string>& sweeps, int jobs, const std::vector<std::string>& sets = kShort,
                             Shard shard = {}) {
  LinearizationStudy study;
  study.base = load_config(std::nullopt, sets);
  for (const std::string& s : sweeps) study.spec.axes.push_back(parse_sweep(s));
  study.spec.shard = shard;
  study.closed_loop = study.base.controller.type != ControllerType::kNone;
  study.points = run_points(study.base, study.spec, study_points(study.base, study.spec), {}, jobs);
  return study;
}

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("aero_test_linstudy_" + name);
  fs::remove_all(dir);
  return dir;
}

}  // namespace

TEST_CASE("sweep specs: lists, linear and log ranges, grid order and shards", "[linearization-study]") {
  const SweepAxis log = parse_sweep("scenario.demand_step_N=1:100:3:log");
  REQUIRE(log.values.size() == 3);
  CHECK(log.values[0] == 1.0);
  CHECK_THAT(log.values[1], Catch::Matchers::WithinRel(10.0, 1e-15));
  CHECK(log.values[2] == 100.0);
  CHECK(log.unit == "N");
  const SweepAxis lin = parse_sweep("vehicle.speed_m_per_s=20:60:9");
  CHECK(lin.values[1] == 25.0);
  CHECK(lin.values.back() == 60.0);
  const std::vector<SweepAxis> axes = {lin, parse_sweep("scenario.demand_step_N=1,10,50")};
  CHECK(grid_size(axes) == 27);
  // Last axis fastest: point 4 = (speed index 1, demand index 1).
  CHECK(grid_values(axes, 4) == std::vector<double>{25.0, 10.0});
  CHECK(grid_point(axes, grid_index(axes, 17)) == 17);
  const Shard shard = parse_shard("2/4");
  CHECK(shard.holds(6));
  CHECK_FALSE(shard.holds(7));
  CHECK_THROWS_WITH(parse_sweep("aero.model=1,2"), Catch::Contains("not a numeric configuration key"));
  CHECK_THROWS_WITH(parse_sweep("scenario.demand_step_N=-1:10:3:log"), Catch::Contains("log range needs start and stop > 0"));
  CHECK_THROWS_WITH(parse_shard("4/4"), Catch::Contains("0 <= K < N"));
  // A value the configuration refuses is an error before anything runs, naming the key.
  StudySpec bad;
  bad.axes = {parse_sweep("vehicle.speed_m_per_s=30,-5")};
  CHECK_THROWS_WITH(study_points(load_config(std::nullopt, {}), bad),
                    Catch::Contains("vehicle.speed_m_per_s") && Catch::Contains("must be > 0"));
}

// A linearisation's error is the Taylor remainder, second order in the excursion: max|e| ∝ a²,
// so the fitted log–log slope over small demands must be 2 (the relative error's 1).
TEST_CASE("small-amplitude exponent of the seed loop is 2", "[linearization-study]") {
  LinearizationStudy study = run_study({"scenario.demand_step_N=0.1:1:4:log"}, 2);
  fit_small_amplitude(study);
  REQUIRE(study.small_amplitude_exponent);
  CHECK_THAT(*study.small_amplitude_exponent, Catch::Matchers::WithinAbs(2.0, 0.05));
  CHECK(study.small_amplitude_points.size() == 4);
  // The open-loop torque step: the same theory.
  std::vector<std::string> open = kShort;
  open.emplace_back("controller.type=\"none\"");
  LinearizationStudy ol = run_study({"scenario.torque_step_N_m=0.01:0.1:4:log"}, 2, open);
  fit_small_amplitude(ol);
  REQUIRE(ol.small_amplitude_exponent);
  CHECK_THAT(*ol.small_amplitude_exponent, Catch::Matchers::WithinAbs(2.0, 0.05));
}

// With nothing to excite it (zero demand), the nonlinear plant sits at ITS trim and the linear one
// at zero at every operating point, so the error is zero to the solver's tolerance (atol 1e-10 on
// states of order 1e-4 m and 1 rad) — only if each point is re-trimmed and re-linearised there.
TEST_CASE("points at the operating point itself give zero error", "[linearization-study]") {
  std::vector<std::string> sets = kShort;
  sets.emplace_back("scenario.demand_step_N=0.0");
  const LinearizationStudy study =
      run_study({"vehicle.speed_m_per_s=25,40,55", "aero.trim_angle_rad=0.5,0.785"}, 2, sets);
  REQUIRE(study.points.size() == 6);
  for (const StudyPoint& p : study.points) {
    INFO("speed " << p.values[0] << " m/s, trim " << p.values[1] << " rad: " << p.message);
    // Some of these loops are linearly unstable (the design is tuned for 40 m/s, pi/4), yet at rest.
    CHECK((p.status == PointStatus::kOk || p.status == PointStatus::kLinearUnstable));
    CHECK(p.max_abs_error_N <= 1e-8);
    CHECK(std::abs(p.steady_state_difference_N) <= 1e-8);
  }
  // A sweep whose points all sit at the base value reproduces a plain `simulate --plant both`
  // of that configuration (run_scenario, with no set-up shared), for every point alike.
  const LinearizationStudy same = run_study({"scenario.demand_step_N=10,10,10"}, 2);
  const ScenarioResult direct = run_scenario(load_config(std::nullopt, {"scenario.t_end_s=1.0"}), PlantSelection::kBoth);
  for (const StudyPoint& p : same.points) {
    CHECK(p.max_abs_error_N == direct.traction_deviation->max_abs);
    CHECK(p.rms_error_N == direct.traction_deviation->rms);
    CHECK(p.relative_error_pct == 100.0 * direct.traction_deviation->max_abs / 10.0);
    CHECK(p.nonlinear->RiseTime == direct.stepinfo[0].RiseTime);
    CHECK(p.linear->SettlingTime == direct.stepinfo[1].SettlingTime);
  }
}

// The seed has a closed-form linearisation (seed_model.md; models::seed_closed_form): the study's
// numerical G(s) at each point must match it, and the closed-loop poles it reports (eigenvalues of
// the linear loop's state matrix) must match the roots of 1 + C(s)·G(s) built from the closed form
// and core's controller — a second, independent path.
TEST_CASE("each point's linearisation matches the seed's closed form", "[linearization-study]") {
  const LinearizationStudy study =
      run_study({"vehicle.speed_m_per_s=20,40,60", "aero.trim_angle_rad=0.3,0.785,1.2"}, 2,
                {"scenario.t_end_s=0.2", "controller.prefilter=1.0"});
  for (const StudyPoint& p : study.points) {
    INFO("speed " << p.values[0] << " m/s, trim " << p.values[1] << " rad");
    CHECK(p.closed_form_difference < 1e-6);
    models::SeedPlantParameters seed;
    seed.speed_m_per_s = p.values[0];
    seed.trim_angle_rad = p.values[1];
    const ControllerConfig c;
    const TransferFunction loop = closed_loop_transfer_function(double_notch_controller(c.gain, c.notch1, c.notch2),
                                                                models::seed_closed_form(seed).plant, 1.0, 1.0);
    double max_real = -1e300;
    for (const Complex& pole : loop.poles()) max_real = std::max(max_real, pole.real());
    CHECK_THAT(p.linear_max_pole_real_per_s, Catch::Matchers::WithinAbs(max_real, 1e-6 * (1.0 + std::abs(max_real))));
    CHECK((p.status == PointStatus::kLinearUnstable) == (max_real > 1e-5));
  }
}

TEST_CASE("results are bit-identical for 1, 2 and 4 threads", "[linearization-study]") {
  const std::vector<std::string> sweeps = {"vehicle.speed_m_per_s=35,40,45", "scenario.demand_step_N=1,20"};
  LinearizationStudy one = run_study(sweeps, 1, kShorter);
  finish_study(one, 1);
  for (const int jobs : {2, 4}) {
    LinearizationStudy many = run_study(sweeps, jobs, kShorter);
    finish_study(many, jobs);
    CHECK(points_csv(many) == points_csv(one));
    CHECK(points_json(many).dump() == points_json(one).dump());
    CHECK(envelope_json(*many.envelope).dump() == envelope_json(*one.envelope).dump());
  }
}

// The envelope is refined by bisection: the bound's bracket is within the stated tolerance, the
// point just inside is within the threshold and the one just outside above it.
TEST_CASE("the envelope bound is bisected to its tolerance", "[linearization-study]") {
  LinearizationStudy study = run_study({"scenario.demand_step_N=2,20"}, 2);
  finish_study(study, 2);
  const EnvelopeAxis& axis = study.envelope->axes.front();
  REQUIRE(axis.upper.value);
  CHECK_FALSE(axis.lower.value);  // the error falls with the demand: no lower crossing
  CHECK(axis.upper.reason == "error");
  CHECK(axis.base == 10.0);  // the base configuration's demand, off the grid, evaluated
  CHECK(axis.upper.outside - axis.upper.inside <= kEnvelopeRelativeTolerance * axis.upper.outside);
  const auto relative_error = [&study](double demand) {
    return evaluate_point(point_config(study.base, study.spec.axes, {demand}), 0, {demand}).relative_error_pct;
  };
  CHECK(relative_error(axis.upper.inside) <= 5.0);
  CHECK(relative_error(axis.upper.outside) > 5.0);
}

TEST_CASE("shards merged give byte-for-byte the unsharded output", "[linearization-study]") {
  const std::vector<std::string> sweeps = {"vehicle.speed_m_per_s=36:44:3", "scenario.demand_step_N=1,20"};
  LinearizationStudy whole = run_study(sweeps, 2, kShorter);
  finish_study(whole, 2);
  const fs::path reference = fresh_dir("whole");
  (void)write_study(whole, reference);
  std::vector<fs::path> shards;
  for (int k = 0; k < 3; ++k) {
    shards.push_back(fresh_dir("shard" + std::to_string(k)));
    (void)write_study(run_study(sweeps, 1, kShorter, {k, 3}), shards.back());
  }
  LinearizationStudy merged = merge_shards({shards[2], shards[0], shards[1]});
  finish_study(merged, 2);
  const fs::path out = fresh_dir("merged");
  (void)write_study(merged, out);
  int compared = 0;
  for (const auto& entry : fs::directory_iterator(reference)) {
    INFO(entry.path().filename());
    CHECK(read_bytes(entry.path()) == read_bytes(out / entry.path().filename()));
    ++compared;
  }
  CHECK(compared >= 5);
  CHECK_THROWS_WITH(merge_shards({shards[0], shards[2]}), Catch::Contains("shard 1/3 is missing"));
  CHECK_THROWS_WITH(merge_shards({shards[0], shards[0], shards[1], shards[2]}), Catch::Contains("given twice"));
  for (const fs::path& d : shards) fs::remove_all(d);
  fs::remove_all(reference);
  fs::remove_all(out);
}

TEST_CASE("points round-trip through the journal exactly", "[linearization-study]") {
  const LinearizationStudy study = run_study({"scenario.demand_step_N=1,80"}, 1);  // 80 N runs away: NaN fields
  const fs::path dir = fresh_dir("journal");
  fs::create_directories(dir);
  {
    StudyJournal journal(dir / "journal.jsonl", {{"study", "x"}}, false);
    for (const StudyPoint& p : study.points) journal.append(point_json(p, study.spec.axes));
  }
  {
    std::ofstream torn(dir / "journal.jsonl", std::ios::app);
    torn << "{\"point\": 7, \"val";  // a kill during a write
  }
  const JournalContents contents = read_journal(dir / "journal.jsonl");
  CHECK(contents.dropped_torn_line);
  REQUIRE(contents.records.size() == study.points.size());
  for (std::size_t i = 0; i < study.points.size(); ++i) {
    const StudyPoint back = point_from_json(contents.records[i], study.spec.axes);
    CHECK(point_json(back, study.spec.axes).dump() == point_json(study.points[i], study.spec.axes).dump());
  }
  CHECK(study.points[1].status == PointStatus::kNonlinearDiverged);
  fs::remove_all(dir);
}

TEST_CASE("point_diverged: a diverging range warning, not a solver failure inside the range", "[linearization-study]") {
  // The warnings of the seed's flap path against the vehicle's rules (models::physical_ranges):
  // the monitors decide, the study only words the status.
  const Config config;  // hard stops off: the flap's travel [0, pi/2] is a diverging rule
  const std::vector<RangeRule> rules = scenario_ranges(config);
  const std::vector<SignalInfo> signals{{"alpha", "rad"}, {"motor_current", "A"}};
  const std::vector<double> t{0.0, 0.1, 0.2};
  const std::vector<RangeWarning> inside = check_ranges(rules, signals, t, {{0.7, 0.8, 0.9}, {0.0, 0.0, 0.0}});
  CHECK(point_diverged(inside, "").empty());
  CHECK(point_diverged(inside, "CV_TOO_MUCH_WORK").empty());  // a solver failure inside the range
  const std::vector<RangeWarning> past = check_ranges(rules, signals, t, {{0.7, 2.0, 0.9}, {0.0, 0.0, 0.0}});
  CHECK_THAT(point_diverged(past, ""), Catch::Contains("flap angle (alpha_rad) = 2 rad at t = 0.1 s"));
  CHECK_THAT(point_diverged(past, "CV_CONV_FAILURE"), Catch::Contains("the solver then stopped: CV_CONV_FAILURE"));
  // A hardware-limit warning (the drive's current) does not make the point diverged.
  const std::vector<RangeWarning> current = check_ranges(rules, signals, t, {{0.7, 0.8, 0.9}, {0.0, 99.0, 0.0}});
  REQUIRE(current.size() == 1);
  CHECK(point_diverged(current, "").empty());
}

TEST_CASE("a point's margins are those of the loop linearised there", "[linearization-study]") {
  // Independent of the frequency-domain crossings: the gain margin of L = K·(L/K) is the top of the
  // stable interval of K (the root locus's imaginary-axis crossing) over the configured K.
  Config config;
  config.scenario.t_end_s = 0.2;
  config.plant.base.speed_m_per_s = 38.0;  // away from the base point: a re-trimmed, re-linearised loop
  const StudyPoint p = evaluate_point(config, 0, {38.0});
  const ConfiguredLoop loop = configured_loop(config);
  const std::vector<GainInterval> stable = stable_gain_intervals(loop.loop_per_gain, 0.0);
  REQUIRE(stable.size() == 1);
  CHECK_THAT(p.linear_gain_margin, Catch::Matchers::WithinRel(stable.front().high / config.controller.gain, 1e-9));
  CHECK(std::isfinite(p.linear_phase_margin_deg));
  CHECK(p.linear_delay_margin_s > 0.0);

  config.controller.type = ControllerType::kNone;  // open loop: no loop, no margins
  const StudyPoint open = evaluate_point(config, 0, {38.0});
  CHECK(std::isnan(open.linear_gain_margin));
}
