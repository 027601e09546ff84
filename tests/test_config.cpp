// Configuration: defaults, layering, and every kind of bad input named precisely.
#include "aero/app/config.hpp"
#include "aero/app/scenario.hpp"

#include <catch2/catch.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

using namespace aero::app;
using Catch::Contains;

namespace {

/// A TOML file in the temp directory that removes itself.
struct TempToml {
  std::filesystem::path path;
  explicit TempToml(const std::string& text, const std::string& name = "aero_test_config.toml")
      : path(std::filesystem::temp_directory_path() / name) {
    std::ofstream(path) << text;
  }
  ~TempToml() { std::filesystem::remove(path); }
};

std::string error_of(const std::optional<std::string>& file, const std::vector<std::string>& sets) {
  try {
    (void)load_config(file, sets);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST_CASE("embedded default equals the report's parameter table", "[config]") {
  const Config c = load_config(std::nullopt, {});
  // shared/seed/active_aero_report.txt, parameter table.
  CHECK(c.plant.base.air_density_kg_per_m3 == 1.225);
  CHECK(c.plant.base.flap_chord_m == 0.2);
  CHECK(c.plant.base.flap_span_m == 0.75);
  CHECK(c.plant.base.speed_m_per_s == 40.0);
  CHECK(c.plant.base.trim_angle_rad == std::numbers::pi / 4.0);
  CHECK(c.plant.base.flap_inertia_kg_m2 == 0.0133);
  CHECK(c.plant.base.spring_N_per_m == 80000.0);
  CHECK(c.plant.base.damper_N_s_per_m == 350.0);
  CHECK(c.plant.base.friction_coefficient == 0.7);
  CHECK(c.plant.base.corner_mass_kg == 375.0);
  CHECK(c.plant.base.aero_model == aero::models::AeroModel::kSeed);
  // shared/design/seed_model.md: the report's final design, double notch.
  CHECK(c.controller.type == aero::ControllerType::kDoubleNotch);
  CHECK(c.controller.gain == 2.80315e-3);
  CHECK(c.controller.notch1.damping == 0.06);
  CHECK(c.controller.notch1.frequency_rad_per_s == 52.0);
  CHECK(c.controller.notch1.pole_rad_per_s == 52.0);
  CHECK(c.controller.notch2.damping == 0.05);
  CHECK(c.controller.notch2.frequency_rad_per_s == 14.0);
  CHECK(c.controller.notch2.pole_rad_per_s == 6.4);
  CHECK(!c.controller.prefilter.has_value());  // "auto"
  CHECK(c.scenario.demand_step_N == 10.0);
  CHECK(c.solver.name == "cvode-bdf");
}

TEST_CASE("file overrides defaults and --set overrides the file", "[config]") {
  const TempToml file("[vehicle]\nspeed_m_per_s = 30.0\ncorner_mass_kg = 400\n[aero]\nmodel = \"seed-ar\"\n");
  const Config c = load_config(file.path.string(), {"vehicle.speed_m_per_s=35", "solver.rtol=1e-6"});
  CHECK(c.plant.base.speed_m_per_s == 35.0);
  CHECK(c.plant.base.corner_mass_kg == 400.0);  // an integer literal is accepted for a number
  CHECK(c.plant.base.aero_model == aero::models::AeroModel::kSeedAspectRatio);
  CHECK(c.solver.rtol == 1e-6);
  CHECK(c.plant.base.flap_chord_m == 0.2);
  const Config bare = load_config(std::nullopt, {"aero.model=seed-ar"});
  CHECK(bare.plant.base.aero_model == aero::models::AeroModel::kSeedAspectRatio);  // bare string accepted
}

TEST_CASE("per-state absolute tolerances are given by state name", "[config][atol]") {
  // The array form was accepted with the seed's 4 entries and then rejected at run time by every
  // loop (8 states) and by the high-fidelity plant: it is refused at load, pointing to the table.
  CHECK_THAT(error_of(std::nullopt, {"solver.atol=[1e-10, 1e-8, 1e-12, 1e-10]"}),
             Contains("solver.atol = an array") && Contains("[solver.atol_per_state]") && Contains("alpha_rad = 1e-10"));
  {
    const TempToml file("[solver]\natol = [1e-10, 1e-8]\n");
    CHECK_THAT(error_of(file.path.string(), {}), Contains(":2") && Contains("[solver.atol_per_state]"));
  }
  // A table, kept in file order (not sorted), each value checked where it is read.
  const TempToml file("[solver.atol_per_state]\ncompression_m = 1e-12\nalpha_rad = 1e-9\n");
  const Config c = load_config(file.path.string(), {});
  using Entries = std::vector<std::pair<std::string, double>>;
  CHECK(c.solver.atol_per_state == Entries{{"compression_m", 1e-12}, {"alpha_rad", 1e-9}});
  CHECK(c.solver.atol == 1e-10);  // the scalar stays for every state not listed
  // --set: one entry added or replaced, or the whole table as an inline table.
  const Config one = load_config(file.path.string(), {"solver.atol_per_state.alpha_rad=1e-11",
                                                      "solver.atol_per_state.motor_current_A=1e-6"});
  CHECK(one.solver.atol_per_state ==
        Entries{{"compression_m", 1e-12}, {"alpha_rad", 1e-11}, {"motor_current_A", 1e-6}});
  CHECK(load_config(std::nullopt, {"solver.atol_per_state={ x_m = 1e-8, a_rad = 2e-8 }"}).solver.atol_per_state ==
        Entries{{"x_m", 1e-8}, {"a_rad", 2e-8}});
  CHECK_THAT(error_of(std::nullopt, {"solver.atol_per_state.alpha_rad=0"}),
             Contains("solver.atol_per_state.alpha_rad = 0") && Contains("> 0"));
  CHECK_THAT(error_of(std::nullopt, {"solver.atol_per_state.alpha_rad=nan"}),
             Contains("solver.atol_per_state.alpha_rad") && Contains("finite"));
  CHECK_THAT(error_of(std::nullopt, {"solver.atol_per_state.alpha_rad=tight"}),
             Contains("solver.atol_per_state.alpha_rad = \"tight\"") && Contains("expected a number"));
  {
    const TempToml bad("[solver.atol_per_state]\nalpha_rad = 1e-10\ncompression_m = -1.0\n");
    CHECK_THAT(error_of(bad.path.string(), {}),
               Contains(":3") && Contains("solver.atol_per_state.compression_m = -1") && Contains("> 0"));
  }
  CHECK_THAT(error_of(std::nullopt, {"solver.atol_per_state=1e-10"}),
             Contains("solver.atol_per_state") && Contains("table"));
}

TEST_CASE("per-state tolerances resolve against the problem's state names", "[config][atol]") {
  SolverConfig solver;
  solver.atol = 1e-10;
  solver.atol_per_state = {{"compression_m", 1e-12}, {"controller_x3", 1e-7}};
  const std::vector<std::string> names = {"alpha_rad", "alpha_rate_rad_per_s", "compression_m",
                                          "compression_rate_m_per_s", "controller_x1", "controller_x2",
                                          "controller_x3", "controller_x4"};
  const aero::Vector atol = resolve_atol_per_state(solver, names);
  REQUIRE(atol.size() == 8);
  CHECK(atol[0] == 1e-10);
  CHECK(atol[2] == 1e-12);
  CHECK(atol[6] == 1e-7);
  CHECK(atol[7] == 1e-10);
  solver.atol_per_state.emplace_back("wheel_displacement_m", 1e-9);
  CHECK_THROWS_AS(resolve_atol_per_state(solver, names), ConfigError);
  try {
    (void)resolve_atol_per_state(solver, names);
  } catch (const ConfigError& e) {
    CHECK_THAT(std::string(e.what()), Contains("solver.atol_per_state.wheel_displacement_m") &&
                                          Contains("not a state") && Contains("alpha_rad, alpha_rate_rad_per_s") &&
                                          Contains("controller_x4"));
  }
}

TEST_CASE("bad values are rejected with the key and the value", "[config]") {
  CHECK_THAT(error_of(std::nullopt, {"vehicle.corner_mass_kg=-375"}),
             Contains("vehicle.corner_mass_kg") && Contains("-375") && Contains("> 0"));
  CHECK_THAT(error_of(std::nullopt, {"suspension.spring_N_per_m=0"}), Contains("suspension.spring_N_per_m"));
  CHECK_THAT(error_of(std::nullopt, {"aero.air_density_kg_per_m3=nan"}),
             Contains("aero.air_density_kg_per_m3") && Contains("finite"));
  CHECK_THAT(error_of(std::nullopt, {"scenario.t_end_s=inf"}), Contains("scenario.t_end_s") && Contains("finite"));
  CHECK_THAT(error_of(std::nullopt, {"aero.trim_angle_rad=2.0"}), Contains("aero.trim_angle_rad") && Contains("(0"));
  CHECK_THAT(error_of(std::nullopt, {"aero.model=vortex"}), Contains("aero.model") && Contains("vortex") && Contains("flat-plate"));
  CHECK_THAT(error_of(std::nullopt, {"actuator.hard_stops=1"}), Contains("actuator.hard_stops") && Contains("true or false"));
  CHECK_THAT(error_of(std::nullopt, {"actuator.angle_min_rad=1.0", "actuator.angle_max_rad=0.5"}),
             Contains("actuator.angle_min_rad") && Contains("actuator.angle_max_rad"));
  CHECK_THAT(error_of(std::nullopt, {"tire.unsprung_mass_kg=-5"}), Contains("tire.unsprung_mass_kg"));
  CHECK_THAT(error_of(std::nullopt, {"controller.anti_windup=clamp"}),
             Contains("controller.anti_windup") && Contains("actuator.torque_limit_N_m"));
  CHECK_THAT(error_of(std::nullopt, {"solver.name=rk99"}), Contains("solver.name") && Contains("cvode-bdf"));
  CHECK_THAT(error_of(std::nullopt, {"solver.rtol=0"}), Contains("solver.rtol"));
  CHECK_THAT(error_of(std::nullopt, {"solver.max_steps=1.5"}), Contains("solver.max_steps") && Contains("integer"));
  CHECK_THAT(error_of(std::nullopt, {"vehicle.speed_m_per_s=fast"}),
             Contains("vehicle.speed_m_per_s") && Contains("\"fast\"") && Contains("number"));
  CHECK_THAT(error_of(std::nullopt, {"controller.type=lqr"}),
             Contains("controller.type") && Contains("lqr") && Contains("double-notch"));
  CHECK_THAT(error_of(std::nullopt, {"controller.prefilter=automatic"}),
             Contains("controller.prefilter") && Contains("\"auto\""));
  CHECK(load_config(std::nullopt, {"controller.prefilter=2.5"}).controller.prefilter == 2.5);
  CHECK(!load_config(std::nullopt, {"controller.prefilter=2.5", "controller.prefilter=auto"}).controller.prefilter);
  CHECK_THAT(error_of(std::nullopt, {"scenario.output_step_s=5", "scenario.t_end_s=3"}),
             Contains("scenario.output_step_s") && Contains("scenario.t_end_s"));
}

TEST_CASE("unknown keys and sections, and malformed assignments", "[config]") {
  CHECK_THAT(error_of(std::nullopt, {"aero.flap_colour=3"}), Contains("aero.flap_colour") && Contains("flap_chord_m"));
  CHECK_THAT(error_of(std::nullopt, {"wings.count=2"}), Contains("wings.count") && Contains("known sections"));
  CHECK_THAT(error_of(std::nullopt, {"aero.flap_chord_m"}), Contains("section.key=value"));
}

TEST_CASE("file errors name the file and the line", "[config]") {
  {
    const TempToml file("[aero]\nflap_chord_m = 0.2\nflap_colour = \"red\"\n");
    CHECK_THAT(error_of(file.path.string(), {}),
               Contains(file.path.string() + ":3") && Contains("unknown key 'aero.flap_colour'"));
  }
  {
    const TempToml file("[vehicle]\ncorner_mass_kg = -1.0\n");
    CHECK_THAT(error_of(file.path.string(), {}), Contains(":2") && Contains("vehicle.corner_mass_kg = -1"));
  }
  {
    const TempToml file("[vehicle]\nspeed_m_per_s = = 3\n");
    CHECK_THAT(error_of(file.path.string(), {}), Contains(file.path.string() + ":2") && Contains("syntax"));
  }
  {
    const TempToml file("speed = 3\n");
    CHECK_THAT(error_of(file.path.string(), {}), Contains("'speed' is not a section"));
  }
  {
    const TempToml file("[wheels]\ncount = 4\n");
    CHECK_THAT(error_of(file.path.string(), {}), Contains("unknown section [wheels]"));
  }
  CHECK_THAT(error_of("/nonexistent/dir/cfg.toml", {}), Contains("/nonexistent/dir/cfg.toml"));
}

TEST_CASE("config show round-trips through TOML", "[config]") {
  const Config c = load_config(std::nullopt, {"aero.model=seed-ar", "vehicle.speed_m_per_s=33.3",
                                              "solver.atol_per_state.compression_m=1e-12",
                                              "solver.atol_per_state.alpha_rad=1e-9", "controller.type=pid",
                                              "controller.anti_windup=clamp", "actuator.torque_limit_N_m=70"});
  const std::string text = to_toml(c);
  CHECK_THAT(text, Contains("[suspension]") && Contains("spring_N_per_m = 80000.0") && Contains("[N/m]"));
  CHECK_THAT(text, Contains("atol_per_state = { compression_m = 1e-12, alpha_rad = 1e-09 }"));
  const TempToml file(text, "aero_test_roundtrip.toml");
  const Config back = load_config(file.path.string(), {});
  CHECK(to_toml(back) == text);
  CHECK(back.plant.base.trim_angle_rad == c.plant.base.trim_angle_rad);  // shortest round-trip formatting is exact
  CHECK(back.solver.atol_per_state == c.solver.atol_per_state);
  CHECK(back.controller.type == aero::ControllerType::kPid);
  CHECK(back.controller.anti_windup == aero::AntiWindup::kClamp);
}

TEST_CASE("every key is documented with a unit or choices", "[config]") {
  const auto keys = config_keys();
  CHECK(keys.size() >= 18);
  for (const auto& k : keys) {
    INFO(k.key);
    CHECK(!k.doc.empty());
  }
}

TEST_CASE("the README documents every configuration key", "[config][docs]") {
  std::ifstream in(std::string(AERO_SOURCE_DIR) + "/README.md");
  REQUIRE(in);
  const std::string readme((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const auto& k : config_keys()) {
    INFO(k.key);
    CHECK(readme.find("`" + k.key + "`") != std::string::npos);
  }
}

TEST_CASE("per-state tolerances by name reach the integrator of every plant", "[config][atol]") {
  const std::string hf = std::string(AERO_SOURCE_DIR) + "/configs/high-fidelity.toml";
  for (const std::optional<std::string>& file : {std::optional<std::string>(), std::optional<std::string>(hf)}) {
    INFO((file ? *file : std::string("default")));
    const std::vector<std::string> base = {"scenario.t_end_s=0.2"};
    const ScenarioResult scalar = run_scenario(load_config(file, base), PlantSelection::kNonlinear);
    // Every state of the built problem named, at the scalar value: nothing changes...
    const Config scalar_config = load_config(file, base);
    const std::vector<std::string> names =
        build_scenario(scalar_config, make_setup(scalar_config), PlantSelection::kNonlinear).front().problem.state_names;
    REQUIRE(names.size() >= 8);  // the loop: plant states and controller states
    std::vector<std::string> same = base;
    std::vector<std::string> loose = base;
    for (const std::string& name : names) {
      same.push_back("solver.atol_per_state." + name + "=1e-10");
      loose.push_back("solver.atol_per_state." + name + "=1e-3");
    }
    const ScenarioResult same_run = run_scenario(load_config(file, same), PlantSelection::kNonlinear);
    CHECK(same_run.runs.front().integration.x == scalar.runs.front().integration.x);
    // ...loose ones change the steps the integrator takes, so the table reached it.
    const ScenarioResult loose_run = run_scenario(load_config(file, loose), PlantSelection::kNonlinear);
    CHECK(loose_run.runs.front().integration.stats.steps < scalar.runs.front().integration.stats.steps);
    // A name that is not a state of the built problem is refused, naming it and the states.
    std::vector<std::string> unknown = base;
    unknown.push_back("solver.atol_per_state.flap_angle=1e-10");
    CHECK_THROWS_WITH(run_scenario(load_config(file, unknown), PlantSelection::kNonlinear),
                      Contains("solver.atol_per_state.flap_angle") && Contains("alpha_rad") &&
                          Contains("controller_x1"));
  }
}

TEST_CASE("config files (-c) layer in order: a later file overrides an earlier one key by key", "[config]") {
  const TempToml plant("[vehicle]\nspeed_m_per_s = 30.0\ncorner_mass_kg = 400\n", "aero_test_plant.toml");
  const TempToml controller("[vehicle]\nspeed_m_per_s = 50.0\n[controller]\ngain = 0.5\n", "aero_test_ctrl.toml");
  const Config c = load_config(std::vector<std::string>{plant.path.string(), controller.path.string()},
                               {"controller.gain=0.25"});
  CHECK(c.plant.base.speed_m_per_s == 50.0);     // the second file wins
  CHECK(c.plant.base.corner_mass_kg == 400.0);   // what only the first file set stays
  CHECK(c.controller.gain == 0.25);              // --set after every file
  // An error names the file it is in.
  const TempToml bad("[controller]\nss_a = [[1.0, 2.0], [3.0]]\n", "aero_test_bad.toml");
  try {
    (void)load_config(std::vector<std::string>{plant.path.string(), bad.path.string()}, {});
    FAIL("no error");
  } catch (const ConfigError& e) {
    CHECK_THAT(e.what(), Contains("aero_test_bad.toml:2: controller.ss_a = [[1.0, 2.0], [3.0]]: row 2 has 1 entries, "
                                  "row 1 has 2"));
  }
}

TEST_CASE("matrix keys read arrays of rows and refuse anything else, naming key and value", "[config]") {
  const TempToml file("[controller]\ntype = \"state-space\"\nss_a = [[-1.0, 0.5], [0.0, -2]]\nss_b = [[1.0], [0.0]]\n"
                      "ss_c = [[3.0, 4.0]]\n");
  const Config c = load_config(file.path.string(), {});
  CHECK(c.controller.state_space.a == aero::NumberMatrix{{-1.0, 0.5}, {0.0, -2.0}});
  CHECK(c.controller.state_space.c == aero::NumberMatrix{{3.0, 4.0}});
  CHECK(c.controller.state_space.br.empty());
  // A flat array is one row (a row vector, or the schedule's speeds).
  CHECK(load_config(std::nullopt, {"controller.ss_c=[1.0, 2.0]"}).controller.state_space.c == aero::NumberMatrix{{1.0, 2.0}});
  CHECK_THAT(error_of(std::nullopt, {"controller.ss_b=[[1.0], [\"x\"]]"}),
             Contains("controller.ss_b = an array: expected an array of rows of numbers"));
  CHECK_THAT(error_of(std::nullopt, {"controller.ss_b=[[1.0], [nan]]"}), Contains("entry (2, 1) = nan"));
  // The matrices must fit together when the loop is built.
  const Config mismatched = load_config(file.path.string(), {"controller.ss_c=[[3.0]]"});
  CHECK_THROWS_WITH(make_setup(mismatched), Contains("controller: C is 1x1, expected 1x2"));
  CHECK_THROWS_WITH(make_setup(load_config(std::nullopt, {"controller.type=state-space"})),
                    Contains("controller.ss_a is empty"));
}
