// The parameter descriptors are the one description of every key: defaults, validation, choices,
// `config show`, the JSON echo and the documentation tables all come from them, and the tables in
// README.md and docs/high_fidelity.md must agree with them (regenerate with `make docs`).
#include "aero/app/config.hpp"
#include "aero/app/parameter_docs.hpp"
#include "aero/app/reports.hpp"
#include "aero/app/scenario.hpp"
#include "aero/models/vehicle_parameters.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <map>
#include <numbers>
#include <set>
#include <sstream>
#include <string>
#include <vector>

using namespace aero;
using namespace aero::app;
using Catch::Contains;

namespace {

std::string read_source_file(const std::string& relative) {
  std::ifstream in(std::string(AERO_SOURCE_DIR) + "/" + relative, std::ios::binary);
  REQUIRE(in);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

std::string config_error(const std::vector<std::string>& sets) {
  try {
    (void)load_config(std::nullopt, sets);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

/// "key=x" with x written exactly (17 significant digits).
std::string fmt_number_assignment(const std::string& key, double x) {
  std::ostringstream out;
  out.precision(17);
  out << key << "=" << x;
  return out.str();
}

/// The rows of a Markdown table (header and separator dropped), by their first cell.
std::map<std::string, std::vector<std::string>> table_rows(const std::string& block) {
  std::map<std::string, std::vector<std::string>> rows;
  std::istringstream lines(block);
  std::string line;
  int index = 0;
  while (std::getline(lines, line)) {
    if (line.rfind("|", 0) != 0) continue;
    if (index++ < 2) continue;  // header, separator
    const std::vector<std::string> cells = markdown_cells(line);
    if (!cells.empty()) rows[cells.front()] = cells;
  }
  return rows;
}

/// Checks one generated table of `document` cell by cell against the descriptors, then as text.
void check_document_table(const std::string& document_name, const std::string& table) {
  INFO(document_name << ", table " << table << " (regenerate with `make docs`)");
  const std::string document = read_source_file(document_name);
  const auto block = generated_block(document, table);
  REQUIRE(block.has_value());
  const auto documented = table_rows(*block);
  const std::vector<DocTableRow> expected = doc_table_rows(table);
  std::set<std::string> expected_keys;
  for (const DocTableRow& row : expected) {
    expected_keys.insert(row.key);
    INFO("key " << row.key);
    const auto it = documented.find(row.key);
    CHECK(it != documented.end());  // the key is documented
    if (it == documented.end()) continue;
    const std::vector<std::string>& cells = it->second;
    REQUIRE(cells.size() == 6);
    CHECK(cells[1] == row.default_value);
    CHECK(cells[2] == row.unit);
    CHECK(cells[3] == row.allowed);  // bounds with their inclusivity, or the choices
    CHECK(cells[4] == row.meaning);
    CHECK(cells[5] == row.source);
  }
  for (const auto& [key, cells] : documented) {
    INFO("documented key " << key);
    CHECK(expected_keys.count(key) == 1);  // no key the code does not have
  }
  CHECK(*block == doc_table_markdown(table));  // and nothing else in the block
}

}  // namespace

TEST_CASE("README and docs/high_fidelity.md parameter tables agree with the descriptors", "[docs]") {
  check_document_table("README.md", "config-keys");
  check_document_table("README.md", "seed-parameters");
  check_document_table("docs/high_fidelity.md", "extension-parameters");
}

TEST_CASE("the documented aero.model choices are the model's own table", "[docs]") {
  // The README used to list only seed and seed-ar; the choices now come from kAeroModelNames.
  const auto rows = doc_table_rows("config-keys");
  const auto row = std::find_if(rows.begin(), rows.end(), [](const DocTableRow& r) { return r.key == "`aero.model`"; });
  REQUIRE(row != rows.end());
  CHECK(row->allowed == "`seed`, `seed-ar`, `flat-plate`, `stall`");
  const std::string readme = read_source_file("README.md");
  CHECK_THAT(readme, Contains("| `aero.model` | `\"seed\"` |  | `seed`, `seed-ar`, `flat-plate`, `stall` |"));
}

TEST_CASE("regenerating a document is idempotent and refuses unknown tables", "[docs]") {
  const std::string readme = read_source_file("README.md");
  CHECK(update_generated_tables(readme) == readme);
  const std::string stale = "x\n<!-- BEGIN GENERATED TABLE config-keys (make docs) -->\n| old |\n"
                            "<!-- END GENERATED TABLE config-keys -->\ny\n";
  const std::string fresh = update_generated_tables(stale);
  CHECK_THAT(fresh, Contains("| `solver.atol_per_state` |") && !Contains("| old |"));
  CHECK(fresh.rfind("x\n<!-- BEGIN", 0) == 0);
  CHECK(fresh.substr(fresh.size() - 2) == "y\n");
  CHECK_THROWS_WITH(update_generated_tables("<!-- BEGIN GENERATED TABLE colours (x) -->\n"), Contains("colours"));
  CHECK_THROWS_WITH(update_generated_tables("<!-- BEGIN GENERATED TABLE config-keys (x) -->\n"),
                    Contains("end marker"));
}

TEST_CASE("every descriptor: its default is valid, and its bounds are enforced at load and by validate",
          "[config][descriptors]") {
  const Config defaults;
  for (const auto& d : config_descriptors()) {
    INFO(d.key);
    CHECK(!d.doc.empty());
    CHECK(!d.source.empty());
    CHECK(!check_value(d, d.default_value()));
    CHECK(toml_text(d.default_value()) == toml_text(d.get(defaults)));
    if (d.kind != ParameterKind::kNumber) continue;
    // Just outside each finite end (the end itself when it is open) is refused, naming the key.
    for (const bool low : {true, false}) {
      const double end = low ? d.bounds.min : d.bounds.max;
      if (!std::isfinite(end)) continue;
      const bool inclusive = low ? d.bounds.min_inclusive : d.bounds.max_inclusive;
      const double outside = inclusive ? (low ? end - 0.5 : end + 0.5) : end;
      const std::string set = fmt_number_assignment(d.key, outside);
      CHECK_THAT(config_error({set}), Contains(d.key) && Contains("must be"));
    }
    CHECK_THAT(config_error({d.key + "=nan"}), Contains(d.key) && Contains("finite"));
  }
  // models::validate reads the same records: a plant parameter set out of bounds in code is refused.
  for (const auto& d : models::vehicle_parameter_descriptors()) {
    if (d.kind != ParameterKind::kNumber || !std::isfinite(d.bounds.min)) continue;
    INFO(d.key);
    models::VehiclePlantParameters p;
    d.set(p, d.bounds.min_inclusive ? d.bounds.min - 0.5 : d.bounds.min);
    CHECK_THROWS_WITH(models::validate(p), Contains(d.key) && Contains("is invalid"));
  }
}

TEST_CASE("enum keys: the choices, the parser and the printer share one table", "[config][descriptors]") {
  const std::map<std::string, std::vector<std::string>> expected = {
      {"aero.model", names_of(models::kAeroModelNames)},
      {"aero.center_of_pressure", names_of(models::kCenterOfPressureNames)},
      {"motor.model", names_of(models::kMotorModelNames)},
      {"tire.model", names_of(models::kTireModelNames)},
      {"road.profile", names_of(models::kRoadProfileNames)},
      {"vehicle.speed_profile", names_of(models::kSpeedProfileNames)},
      {"controller.type", names_of(kControllerTypeNames)},
      {"controller.anti_windup", names_of(kAntiWindupNames)},
      {"controller.discretization", names_of(kDiscretizationNames)}};
  for (const auto& d : config_descriptors()) {
    if (d.kind != ParameterKind::kChoice || d.key == "solver.name") continue;
    INFO(d.key);
    REQUIRE(expected.count(d.key) == 1);
    CHECK(d.choices == expected.at(d.key));
    // Each choice is parsed once, at load, and printed back as written.
    for (const std::string& choice : d.choices) {
      std::vector<std::string> sets = {d.key + "=" + choice};
      if (d.key == "controller.anti_windup") sets.push_back("actuator.torque_limit_N_m=70");
      const Config c = load_config(std::nullopt, sets);
      CHECK(std::get<std::string>(d.get(c)) == choice);
    }
  }
  const Config c = load_config(std::nullopt, {"controller.type=pid-pd", "controller.anti_windup=back-calculation",
                                              "actuator.torque_limit_N_m=70", "aero.model=stall"});
  CHECK(c.controller.type == ControllerType::kPidPd);
  CHECK(c.controller.anti_windup == AntiWindup::kBackCalculation);
  CHECK(c.plant.base.aero_model == models::AeroModel::kStall);
}

TEST_CASE("config_keys, config show and the JSON echo list exactly the descriptors", "[config][descriptors]") {
  const Config c;
  const std::string toml = to_toml(c);
  const nlohmann::json j = to_json(c);
  const auto keys = config_keys();
  REQUIRE(keys.size() == config_descriptors().size());
  std::size_t i = 0;
  for (const auto& d : config_descriptors()) {
    INFO(d.key);
    CHECK(keys[i++].key == d.key);
    const auto dot = d.key.find('.');
    const std::string section = d.key.substr(0, dot);
    const std::string name = d.key.substr(dot + 1);
    CHECK_THAT(toml, Contains("\n" + name + " = " + toml_text(d.get(c)) + "  # "));
    CHECK(j.contains(section));
    if (j.contains(section)) CHECK(j[section].contains(name));
  }
}

TEST_CASE("issue 14: span efficiency and centre-of-pressure fractions are validated keys that act",
          "[config][docs][issue14]") {
  // docs/high_fidelity.md listed them with defaults, but --set rejected them as unknown keys.
  const Config stall = load_config(std::nullopt, {"aero.model=stall", "aero.trim_angle_rad=0.1"});
  const Config stall_e = load_config(std::nullopt, {"aero.model=stall", "aero.trim_angle_rad=0.1",
                                                    "aero.span_efficiency=0.9"});
  CHECK(stall_e.plant.aero.span_efficiency == 0.9);
  // A larger e: less induced drag at the attached-flow trim angle.
  CHECK(models::vehicle_trim(stall_e.plant).drag_N < models::vehicle_trim(stall.plant).drag_N);

  const Config moving = load_config(std::nullopt, {"aero.center_of_pressure=moving"});
  const Config moving_f = load_config(std::nullopt, {"aero.center_of_pressure=moving",
                                                     "aero.cp_fraction_small_angle=0.3", "aero.cp_fraction_normal=0.6"});
  CHECK(moving_f.plant.aero.cp_fraction_small_angle == 0.3);
  CHECK(moving_f.plant.aero.cp_fraction_normal == 0.6);
  // x_cp = L·(f₀ + (f₉₀ − f₀)·sin α₀) grows from 0.1 m·(0.25 + 0.25·0.7071) to 0.1 m·(0.3 + 0.3·0.7071),
  // so the hold torque scales by the same ratio (the forces do not depend on x_cp).
  const double ratio = (0.3 + 0.3 * std::sin(std::numbers::pi / 4)) / (0.25 + 0.25 * std::sin(std::numbers::pi / 4));
  CHECK_THAT(models::vehicle_trim(moving_f.plant).torque_N_m,
             Catch::Matchers::WithinRel(ratio * models::vehicle_trim(moving.plant).torque_N_m, 1e-9));

  CHECK_THAT(config_error({"aero.span_efficiency=0"}), Contains("aero.span_efficiency = 0") && Contains("(0, 1]"));
  CHECK_THAT(config_error({"aero.span_efficiency=1.2"}), Contains("aero.span_efficiency"));
  CHECK_THAT(config_error({"aero.cp_fraction_small_angle=-0.1"}),
             Contains("aero.cp_fraction_small_angle = -0.1") && Contains("[0, 1]"));
  CHECK_THAT(config_error({"aero.cp_fraction_normal=1.5"}), Contains("aero.cp_fraction_normal = 1.5"));
  // braking_end_s is derived (documented so), not a key.
  CHECK_THAT(config_error({"vehicle.braking_end_s=2"}), Contains("unknown key 'vehicle.braking_end_s'"));
  const std::string doc = read_source_file("docs/high_fidelity.md");
  CHECK_THAT(doc, Contains("t_e is derived, not a configuration key") && Contains("`braking_end_s(p)`"));
}

TEST_CASE("issue 14: the documented electrical power is what the plant outputs, sign included",
          "[docs][issue14]") {
  const std::string doc = read_source_file("docs/high_fidelity.md");
  CHECK_THAT(doc, Contains("**P = V·i**") && Contains("**P = τ_m·α'**") && Contains("**P < 0 is regenerative**"));
  for (const auto motor : {models::MotorModel::kIdeal, models::MotorModel::kDc}) {
    INFO(models::to_string(motor));
    models::VehiclePlantParameters p;
    p.motor.model = motor;
    const models::VehicleLayout layout = models::vehicle_layout(p);
    const models::VehicleTrim trim = models::vehicle_trim(p);
    // The flap falling (α' < 0) while the motor pushes it up (τ > 0, i > 0): the flap back-drives
    // the motor, power flows back to the supply.
    Vector x = trim.x;
    x[layout.alpha_rate] = -2.0;
    Vector y(models::vehicle::kNumOutputs);
    models::vehicle_outputs<double>(p, layout, x, trim.u, y);
    if (motor == models::MotorModel::kIdeal) {
      CHECK(y[models::vehicle::kElectricalPower] == y[models::vehicle::kMotorTorque] * x[layout.alpha_rate]);
    } else {
      CHECK(y[models::vehicle::kElectricalPower] == y[models::vehicle::kMotorVoltage] * x[layout.motor_current]);
    }
    CHECK(y[models::vehicle::kElectricalPower] < 0.0);  // regenerative, not clipped
  }
}

TEST_CASE("issue 14: the rigid body equation's F_L(alpha0) is the nominal-speed constant", "[docs][issue14]") {
  const std::string doc = read_source_file("docs/high_fidelity.md");
  CHECK_THAT(doc, Contains("F_L(α₀) is the trim downforce at the nominal speed"));
  const Config c = load_config(std::nullopt, {"vehicle.speed_profile=braking"});
  const models::VehiclePlantParameters& p = c.plant;
  const models::VehicleLayout layout = models::vehicle_layout(p);
  const models::VehicleTrim trim = models::vehicle_trim(p);
  Vector u = trim.u;
  u[models::vehicle::kSpeed] = models::speed_at(p, 2.0);  // braking: below the nominal 40 m/s
  REQUIRE(u[models::vehicle::kSpeed] < p.base.speed_m_per_s);
  Vector xdot(layout.n_states);
  models::vehicle_rhs<double>(p, layout, models::FlapMode::kFree, trim.x, u, xdot);
  const double lift_now = models::vehicle_aero_loads<double, double>(p, p.base.trim_angle_rad,
                                                                     u[models::vehicle::kSpeed]).downforce_N;
  CHECK(xdot[layout.compression_rate] ==
        (lift_now - models::vehicle_reference_downforce_N(p) - 0.0 - 0.0) / p.base.corner_mass_kg);
}

TEST_CASE("issue 14: the documented output columns are the ones each extension adds", "[docs][issue14]") {
  const std::string doc = read_source_file("docs/high_fidelity.md");
  const auto start = doc.find("| setting | columns it adds |");
  REQUIRE(start != std::string::npos);
  const auto rows = table_rows(doc.substr(start, doc.find("\n\n", start) - start));
  const auto columns_of = [](const std::vector<std::string>& sets) {
    const Config c = load_config(std::nullopt, sets);
    const ScenarioSetup setup = make_setup(c);
    std::vector<std::string> names;
    const std::vector<ScenarioProblem> problems = build_scenario(c, setup, PlantSelection::kNonlinear);
    for (const SignalInfo& s : problems.front().signals) {
      names.push_back("`" + column_name(s, "nonlinear") + "`");
    }
    return names;
  };
  const auto listed = [](const std::string& cell) {
    std::vector<std::string> names;
    std::size_t pos = 0;
    while ((pos = cell.find('`', pos)) != std::string::npos) {
      const auto end = cell.find('`', pos + 1);
      names.push_back(cell.substr(pos, end - pos + 1));
      pos = end + 1;
      if (cell.compare(pos, 9, " (and `de") == 0) break;  // demand_N is not a plant signal
    }
    return names;
  };
  const std::vector<std::string> open_loop = {"controller.type=none"};
  const std::vector<std::string> base = columns_of(open_loop);
  REQUIRE(rows.count("always") == 1);
  CHECK(listed(rows.at("always")[1]) == base);
  const std::vector<std::pair<std::string, std::vector<std::string>>> settings = {
      {"`controller.type` ≠ `\"none\"` (closed loop)", {}},
      {"`motor.model = \"dc\"`", {"motor.model=dc"}},
      {"`tire.model = \"deflecting\"`", {"tire.model=deflecting"}},
      {"`vehicle.speed_profile = \"braking\"`", {"vehicle.speed_profile=braking"}},
      {"`road.profile = \"bump\"` or `\"sine\"`", {"road.profile=bump"}}};
  REQUIRE(rows.size() == settings.size() + 1);
  for (const auto& [row, sets] : settings) {
    INFO(row);
    REQUIRE(rows.count(row) == 1);
    std::vector<std::string> with = sets;
    if (!sets.empty()) with.push_back("controller.type=none");
    std::vector<std::string> added = columns_of(with);
    added.erase(added.begin(), added.begin() + static_cast<std::ptrdiff_t>(base.size()));
    CHECK(listed(rows.at(row)[1]) == added);
  }
  CHECK(columns_of({"road.profile=sine", "controller.type=none"}) == columns_of({"road.profile=bump", "controller.type=none"}));
}
