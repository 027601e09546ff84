// The linearisation study's files (points.csv, points.json, summary.json, envelope.json,
// base_config.toml, the plot), the journal records, shard merging and the two commands.
#include "aero/app/interrupt.hpp"
#include "aero/app/json_number.hpp"
#include "aero/app/linearization_study.hpp"
#include "aero/app/output_files.hpp"
#include "aero/app/reports.hpp"
#include "aero/app/study_journal.hpp"
#include "source_helpers.hpp"
#include "aero/core/integrator.hpp"

#include <fmt/format.h>

#include <unistd.h>  // isatty (POSIX)

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <iterator>
#include <limits>
#include <map>
#include <stdexcept>
#include <thread>

namespace aero::app {
namespace {

/// The stepinfo fields as columns: MATLAB's name, its unit in column names, the member.
struct StepInfoColumn {
  const char* name;
  const char* unit;
  double StepInfo::*member;
};
constexpr StepInfoColumn kStepInfoColumns[] = {
    {"RiseTime", "s", &StepInfo::RiseTime},         {"TransientTime", "s", &StepInfo::TransientTime},
    {"SettlingTime", "s", &StepInfo::SettlingTime}, {"SettlingMin", "N", &StepInfo::SettlingMin},
    {"SettlingMax", "N", &StepInfo::SettlingMax},   {"Overshoot", "pct", &StepInfo::Overshoot},
    {"Undershoot", "pct", &StepInfo::Undershoot},   {"Peak", "N", &StepInfo::Peak},
    {"PeakTime", "s", &StepInfo::PeakTime},         {"SteadyStateValue", "N", &StepInfo::SteadyStateValue},
};

/// The scalar fields of a point, in column order after `message`; the JSON uses the same names.
struct ScalarColumn {
  const char* name;
  double StudyPoint::*member;
};
constexpr ScalarColumn kLeadingColumns[] = {
    {"max_abs_error_N", &StudyPoint::max_abs_error_N},
    {"rms_error_N", &StudyPoint::rms_error_N},
    {"relative_error_pct", &StudyPoint::relative_error_pct},
    {"steady_state_difference_N", &StudyPoint::steady_state_difference_N},
    {"linear_max_pole_real_per_s", &StudyPoint::linear_max_pole_real_per_s},
    {"linear_gain_margin", &StudyPoint::linear_gain_margin},
    {"linear_phase_margin_deg", &StudyPoint::linear_phase_margin_deg},
    {"linear_delay_margin_s", &StudyPoint::linear_delay_margin_s},
};
constexpr ScalarColumn kTrailingColumns[] = {
    {"rms_relative_error_pct", &StudyPoint::rms_relative_error_pct},
    {"steady_state_difference_pct", &StudyPoint::steady_state_difference_pct},
    {"nonlinear_peak_alpha_rad", &StudyPoint::nonlinear_peak_alpha_rad},
    {"nonlinear_min_alpha_rad", &StudyPoint::nonlinear_min_alpha_rad},
    {"closed_form_difference", &StudyPoint::closed_form_difference},
};

/// A CSV number: shortest round-trip text; NaN (undefined) empty; ±Inf as "Inf"/"-Inf".
std::string csv_number(double x) {
  if (std::isnan(x)) return {};
  if (std::isinf(x)) return x > 0 ? "Inf" : "-Inf";
  return fmt::format("{}", x);
}

std::string csv_quote(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

/// json_number's inverse: null → NaN, "Inf"/"-Inf" → ±∞.
double number_from_json(const nlohmann::json& j) {
  if (j.is_null()) return kNaN;
  if (j.is_string()) {
    const std::string s = j.get<std::string>();
    if (s == "Inf") return std::numeric_limits<double>::infinity();
    if (s == "-Inf") return -std::numeric_limits<double>::infinity();
    throw std::runtime_error(fmt::format("'{}' is not a number", s));
  }
  return j.get<double>();
}

nlohmann::json stepinfo_record(const std::optional<StepInfo>& info) {
  if (!info) return nullptr;
  nlohmann::json j = nlohmann::json::object();
  for (const StepInfoColumn& c : kStepInfoColumns) j[c.name] = json_number((*info).*c.member);
  return j;
}

std::optional<StepInfo> stepinfo_from(const nlohmann::json& j) {
  if (j.is_null()) return std::nullopt;
  StepInfo info{};
  for (const StepInfoColumn& c : kStepInfoColumns) info.*c.member = number_from_json(j.at(c.name));
  return info;
}

nlohmann::json axes_json(const std::vector<SweepAxis>& axes) {
  nlohmann::json j = nlohmann::json::array();
  for (const SweepAxis& a : axes) {
    j.push_back({{"key", a.key}, {"spec", a.spec}, {"unit", a.unit}, {"log", a.log}, {"values", a.values}});
  }
  return j;
}

std::size_t count_status(const LinearizationStudy& study, PointStatus status) {
  return static_cast<std::size_t>(std::count_if(study.points.begin(), study.points.end(),
                                                [status](const StudyPoint& p) { return p.status == status; }));
}

constexpr PointStatus kAllStatuses[] = {PointStatus::kOk, PointStatus::kLinearUnstable, PointStatus::kNonlinearDiverged,
                                        PointStatus::kTrimFailed, PointStatus::kSolverFailed};

}  // namespace

nlohmann::json point_json(const StudyPoint& p, const std::vector<SweepAxis>& axes) {
  nlohmann::json values = nlohmann::json::object();
  for (std::size_t k = 0; k < axes.size(); ++k) values[axes[k].key] = json_number(p.values[k]);
  nlohmann::json j = {{"point", p.index}, {"values", values}, {"status", to_string(p.status)}, {"message", p.message}};
  for (const ScalarColumn& c : kLeadingColumns) j[c.name] = json_number(p.*c.member);
  j["nonlinear"] = stepinfo_record(p.nonlinear);
  j["linear"] = stepinfo_record(p.linear);
  for (const ScalarColumn& c : kTrailingColumns) j[c.name] = json_number(p.*c.member);
  return j;
}

StudyPoint point_from_json(const nlohmann::json& j, const std::vector<SweepAxis>& axes) {
  StudyPoint p;
  p.index = j.at("point").get<std::size_t>();
  for (const SweepAxis& a : axes) p.values.push_back(number_from_json(j.at("values").at(a.key)));
  p.status = parse_point_status(j.at("status").get<std::string>());
  p.message = j.at("message").get<std::string>();
  for (const ScalarColumn& c : kLeadingColumns) p.*c.member = number_from_json(j.at(c.name));
  p.nonlinear = stepinfo_from(j.at("nonlinear"));
  p.linear = stepinfo_from(j.at("linear"));
  for (const ScalarColumn& c : kTrailingColumns) p.*c.member = number_from_json(j.at(c.name));
  return p;
}

std::string points_csv(const LinearizationStudy& study) {
  std::vector<std::string> header;
  for (const SweepAxis& a : study.spec.axes) header.push_back(a.key);
  header.emplace_back("status");
  header.emplace_back("message");
  for (const ScalarColumn& c : kLeadingColumns) header.emplace_back(c.name);
  for (const char* side : {"nonlinear", "linear", "difference"}) {
    for (const StepInfoColumn& c : kStepInfoColumns) header.push_back(fmt::format("{}_{}_{}", side, c.name, c.unit));
  }
  for (const ScalarColumn& c : kTrailingColumns) header.emplace_back(c.name);
  std::string csv = fmt::format("{}\n", fmt::join(header, ","));
  for (const StudyPoint& p : study.points) {
    std::vector<std::string> row;
    for (const double v : p.values) row.push_back(csv_number(v));
    row.push_back(to_string(p.status));
    row.push_back(csv_quote(p.message));
    for (const ScalarColumn& c : kLeadingColumns) row.push_back(csv_number(p.*c.member));
    for (const std::optional<StepInfo>* side : {&p.nonlinear, &p.linear}) {
      for (const StepInfoColumn& c : kStepInfoColumns) row.push_back(*side ? csv_number((**side).*c.member) : "");
    }
    for (const StepInfoColumn& c : kStepInfoColumns) {
      row.push_back(p.nonlinear && p.linear ? csv_number((*p.nonlinear).*c.member - (*p.linear).*c.member) : "");
    }
    for (const ScalarColumn& c : kTrailingColumns) row.push_back(csv_number(p.*c.member));
    csv += fmt::format("{}\n", fmt::join(row, ","));
  }
  return csv;
}

nlohmann::json points_json(const LinearizationStudy& study) {
  nlohmann::json points = nlohmann::json::array();
  for (const StudyPoint& p : study.points) points.push_back(point_json(p, study.spec.axes));
  return {{"sweep", axes_json(study.spec.axes)}, {"points", points}};
}

nlohmann::json study_identity(const Config& base, const StudySpec& spec) {
  nlohmann::json sweep = nlohmann::json::array();
  for (const SweepAxis& a : spec.axes) sweep.push_back({{"key", a.key}, {"spec", a.spec}});
  return {{"sweep", sweep}, {"config", to_json(base)}, {"shard", fmt::format("{}/{}", spec.shard.index, spec.shard.count)}};
}

nlohmann::json summary_json(const LinearizationStudy& study) {
  nlohmann::json counts = nlohmann::json::object();
  for (const PointStatus s : kAllStatuses) counts[to_string(s)] = count_status(study, s);
  double closed_form = kNaN;
  for (const StudyPoint& p : study.points) {
    if (std::isfinite(p.closed_form_difference)) {
      closed_form = std::isnan(closed_form) ? p.closed_form_difference : std::max(closed_form, p.closed_form_difference);
    }
  }
  nlohmann::json j = {
      {"study", "linearization"},
      {"closed_loop", study.closed_loop},
      {"signal", "traction: additional traction dF_f [N], nonlinear plant against its linearisation at each point"},
      {"sweep", axes_json(study.spec.axes)},
      {"grid_points", grid_size(study.spec.axes)},
      {"points", study.points.size()},
      {"metric", study.spec.metric},
      {"threshold_pct", study.spec.threshold_pct},
      {"counts", counts},
      {"small_amplitude_key", study.closed_loop ? "scenario.demand_step_N" : "scenario.torque_step_N_m"},
      {"small_amplitude_exponent",
       study.small_amplitude_exponent ? json_number(*study.small_amplitude_exponent) : nlohmann::json(nullptr)},
      {"small_amplitude_points", study.small_amplitude_points},
      {"max_closed_form_difference", json_number(closed_form)},
      {"base_config", to_json(study.base)},
      {"solver", {{"name", study.base.solver.name}, {"rtol", study.base.solver.rtol}, {"atol", study.base.solver.atol}}},
      {"versions", versions_json()}};
  j["shard"] = study.spec.shard.whole() ? nlohmann::json(nullptr)
                                        : nlohmann::json{{"index", study.spec.shard.index}, {"count", study.spec.shard.count}};
  return j;
}

nlohmann::json envelope_json(const Envelope& e) {
  nlohmann::json axes = nlohmann::json::array();
  const auto bound = [](const EnvelopeBound& b) { return b.value ? json_number(*b.value) : nlohmann::json(nullptr); };
  const auto reason = [](const EnvelopeBound& b) { return b.value ? nlohmann::json(b.reason) : nlohmann::json(nullptr); };
  const auto bracket = [](const EnvelopeBound& b) {
    return b.value ? nlohmann::json{json_number(b.inside), json_number(b.outside)} : nlohmann::json(nullptr);
  };
  for (const EnvelopeAxis& a : e.axes) {
    axes.push_back({{"key", a.key},
                    {"unit", a.unit},
                    {"base", json_number(a.base)},
                    {"lower", bound(a.lower)},
                    {"upper", bound(a.upper)},
                    {"lower_reason", reason(a.lower)},
                    {"upper_reason", reason(a.upper)},
                    {"lower_bracket", bracket(a.lower)},
                    {"upper_bracket", bracket(a.upper)},
                    {"lower_detail", a.lower.value ? nlohmann::json(a.lower.detail) : nlohmann::json(nullptr)},
                    {"upper_detail", a.upper.value ? nlohmann::json(a.upper.detail) : nlohmann::json(nullptr)},
                    {"base_outside", a.base_outside ? nlohmann::json(*a.base_outside) : nlohmann::json(nullptr)},
                    {"bisection_steps", a.lower.bisection_steps + a.upper.bisection_steps}});
  }
  return {{"threshold_pct", e.threshold_pct},
          {"metric", e.metric},
          {"relative_tolerance", kEnvelopeRelativeTolerance},
          {"axes", axes}};
}

std::string envelope_text(const Envelope& e) {
  std::string out = fmt::format(
      "Validity envelope ({} <= {:g} %, linearised loop stable; from the base point along each axis, bisection to "
      "{:g} %):\n",
      e.metric, e.threshold_pct, 100.0 * kEnvelopeRelativeTolerance);
  for (const EnvelopeAxis& a : e.axes) {
    const std::string unit = a.unit == "-" ? "" : " " + a.unit;
    if (a.base_outside) {
      out += fmt::format("  {}: the base point ({:.4g}{}) itself is outside ({})\n", a.key, a.base, unit, *a.base_outside);
      continue;
    }
    const EnvelopeBound& lo = a.lower;
    const EnvelopeBound& hi = a.upper;
    std::string range;
    if (lo.value && hi.value) {
      range = fmt::format("in [{:.4g}, {:.4g}]{}", *lo.value, *hi.value, unit);
    } else if (hi.value) {
      range = fmt::format("<= {:.4g}{}", *hi.value, unit);
    } else if (lo.value) {
      range = fmt::format(">= {:.4g}{}", *lo.value, unit);
    } else {
      range = "over the whole sweep";
    }
    const bool error_bound = (lo.value && lo.reason == "error") || (hi.value && hi.reason == "error");
    const bool unstable_bound = (lo.value && lo.reason == "unstable") || (hi.value && hi.reason == "unstable");
    if (!unstable_bound) {
      out += fmt::format("  linear model within {:g} % for {} {}", e.threshold_pct, a.key, range);
    } else if (!error_bound) {
      out += fmt::format("  loop linearly stable (and linear model within {:g} %) for {} {}", e.threshold_pct, a.key, range);
    } else {
      out += fmt::format("  linear model within {:g} % and loop linearly stable for {} {}", e.threshold_pct, a.key, range);
    }
    for (const auto* b : {&lo, &hi}) {
      if (!b->value) continue;
      out += fmt::format("; {} {:.4g}{}: {}", b == &lo ? "below" : "above", *b->value, unit, b->detail);
    }
    out += "\n";
  }
  return out;
}

std::string study_text(const LinearizationStudy& study) {
  std::string out = fmt::format("Linearisation study: {} point(s){}; ", study.points.size(),
                                study.spec.shard.whole() ? std::string()
                                                         : fmt::format(" (shard {}/{} of {})", study.spec.shard.index,
                                                                       study.spec.shard.count, grid_size(study.spec.axes)));
  std::vector<std::string> counts;
  for (const PointStatus s : kAllStatuses) {
    if (const std::size_t n = count_status(study, s)) counts.push_back(fmt::format("{} {}", n, to_string(s)));
  }
  out += fmt::format("{}\n", fmt::join(counts, ", "));
  if (study.small_amplitude_exponent) {
    const double p = *study.small_amplitude_exponent;
    out += fmt::format("Small-amplitude exponent of max |error| over the {} smallest amplitudes: {:.4f} (relative error "
                       "{:.4f}); {}\n",
                       study.small_amplitude_points.size(), p, p - 1.0,
                       std::abs(p - 2.0) <= 0.1
                           ? "2 as a linearisation error of a smooth plant must be"
                           : "NOT 2: the error does not vanish like amplitude^2 here (amplitudes not yet small, a "
                             "disturbance, or a non-smooth element: stops, limits, clipping)");
  }
  if (study.envelope) out += envelope_text(*study.envelope);
  return out;
}

std::string study_plot_name(const LinearizationStudy& study) {
  if (!study.spec.shard.whole()) return {};
  if (study.spec.axes.size() == 1) return "relative_error.png";
  if (study.spec.axes.size() == 2) return "relative_error_map.png";
  return {};
}

std::string write_study(const LinearizationStudy& study, const std::filesystem::path& directory) {
  OutputFileSet files(directory);
  files.write("points.csv", points_csv(study));
  files.write("points.json", points_json(study).dump(2) + "\n");
  files.write("summary.json", summary_json(study).dump(2) + "\n");
  files.write("base_config.toml", to_toml(study.base));
  if (study.envelope) files.write("envelope.json", envelope_json(*study.envelope).dump(2) + "\n");
  std::string problem;
  const std::string plot = study_plot_name(study);
  if (!plot.empty()) problem = plot_study(study, files.reserve(plot));
  if (plot.empty() && study.spec.shard.whole()) problem = "no plot for a sweep of more than two keys";
  stop_if_interrupted("writing the outputs");  // after it, the renames all finish (see run_simulate)
  files.commit();
  // A previous study's files that this one does not write (its envelope or plot, a plot that
  // failed now) would not belong to these points.
  for (const char* name : {"envelope.json", "relative_error.png", "relative_error_map.png"}) {
    const bool written = (name == std::string("envelope.json") && study.envelope) || (name == plot && problem.empty());
    std::error_code ec;
    if (!written) std::filesystem::remove(directory / name, ec);
  }
  return problem;
}

namespace {

nlohmann::json read_json_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(fmt::format("cannot read '{}'", path.string()));
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw std::runtime_error(fmt::format("'{}' is not valid JSON: {}", path.string(), e.what()));
  }
}

/// One shard directory as written by write_study.
struct ShardFiles {
  std::filesystem::path directory;
  nlohmann::json summary;
  Config base;
  StudySpec spec;
  std::vector<StudyPoint> points;
};

ShardFiles read_shard(const std::filesystem::path& directory) {
  ShardFiles s;
  s.directory = directory;
  s.summary = read_json_file(directory / "summary.json");
  if (s.summary.value("study", "") != "linearization") {
    throw std::runtime_error(fmt::format("'{}' is not the output of study linearization", directory.string()));
  }
  if (s.summary.at("shard").is_null()) {
    throw std::runtime_error(fmt::format("'{}' holds a whole study, not a shard (--shard K/N)", directory.string()));
  }
  try {
    s.base = load_config((directory / "base_config.toml").string(), {});
  } catch (const ConfigError& e) {
    throw std::runtime_error(fmt::format("'{}': {}", (directory / "base_config.toml").string(), e.what()));
  }
  for (const auto& a : s.summary.at("sweep")) {
    s.spec.axes.push_back(parse_sweep(a.at("key").get<std::string>() + "=" + a.at("spec").get<std::string>()));
  }
  s.spec.metric = s.summary.at("metric").get<std::string>();
  s.spec.threshold_pct = s.summary.at("threshold_pct").get<double>();
  s.spec.shard = {s.summary.at("shard").at("index").get<int>(), s.summary.at("shard").at("count").get<int>()};
  const nlohmann::json points = read_json_file(directory / "points.json");
  for (const auto& p : points.at("points")) s.points.push_back(point_from_json(p, s.spec.axes));
  return s;
}

}  // namespace

LinearizationStudy merge_shards(const std::vector<std::filesystem::path>& directories) {
  if (directories.empty()) throw std::invalid_argument("study merge needs the shard directories");
  std::vector<ShardFiles> shards;
  for (const auto& d : directories) shards.push_back(read_shard(d));
  const ShardFiles& first = shards.front();
  const auto identity = [](const ShardFiles& s) {
    StudySpec whole = s.spec;
    whole.shard = {};
    nlohmann::json id = study_identity(s.base, whole);
    id["metric"] = s.spec.metric;
    id["threshold_pct"] = s.spec.threshold_pct;
    return id;
  };
  const int count = first.spec.shard.count;
  std::vector<const ShardFiles*> by_index(static_cast<std::size_t>(count), nullptr);
  for (const ShardFiles& s : shards) {
    if (identity(s) != identity(first)) {
      throw std::runtime_error(fmt::format("'{}' is a shard of a different study than '{}' (sweep, configuration, "
                                           "metric or threshold differ)",
                                           s.directory.string(), first.directory.string()));
    }
    if (s.spec.shard.count != count) {
      throw std::runtime_error(fmt::format("'{}' is shard {}/{}, but '{}' is one of {}", s.directory.string(),
                                           s.spec.shard.index, s.spec.shard.count, first.directory.string(), count));
    }
    const auto k = static_cast<std::size_t>(s.spec.shard.index);
    if (by_index[k] != nullptr) {
      throw std::runtime_error(fmt::format("shard {}/{} is given twice: '{}' and '{}'", k, count,
                                           by_index[k]->directory.string(), s.directory.string()));
    }
    by_index[k] = &s;
  }
  for (std::size_t k = 0; k < by_index.size(); ++k) {
    if (by_index[k] == nullptr) throw std::runtime_error(fmt::format("shard {}/{} is missing", k, count));
  }
  LinearizationStudy study;
  study.spec = first.spec;
  study.spec.shard = {};
  study.base = first.base;
  study.closed_loop = study.base.controller.type != ControllerType::kNone;
  for (const ShardFiles& s : shards) {
    for (const StudyPoint& p : s.points) {
      if (!s.spec.shard.holds(p.index)) {
        throw std::runtime_error(fmt::format("'{}': point {} does not belong to shard {}/{}", s.directory.string(),
                                             p.index, s.spec.shard.index, count));
      }
      study.points.push_back(p);
    }
  }
  std::sort(study.points.begin(), study.points.end(), [](const StudyPoint& a, const StudyPoint& b) { return a.index < b.index; });
  if (study.points.size() != grid_size(study.spec.axes)) {
    throw std::runtime_error(fmt::format("the shards hold {} of the grid's {} points (an unfinished shard?)",
                                         study.points.size(), grid_size(study.spec.axes)));
  }
  return study;
}

// ================================================================================================
// The commands

namespace {

int default_jobs(int jobs) {
  if (jobs < 0) throw std::invalid_argument(fmt::format("--jobs {}: must be >= 1 (0 or absent: one per core)", jobs));
  if (jobs > 0) return jobs;
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

std::string shell_quote(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-+=:,./@%") ==
                        std::string::npos) {
    return s;
  }
  std::string out = "'";
  for (const char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

/// The command line that resumes `command`.
std::string resume_command(const LinearizationCommand& c) {
  std::string out = "activeaero study linearization";
  for (const auto& f : c.config_files) out += " -c " + shell_quote(f);
  for (const auto& a : c.assignments) out += " --set " + shell_quote(a);
  for (const auto& s : c.sweeps) out += " --sweep " + shell_quote(s);
  out += fmt::format(" --threshold {:g} --metric {}", c.threshold_pct, c.metric);
  if (c.jobs > 0) out += fmt::format(" --jobs {}", c.jobs);
  if (!c.shard.empty()) out += " --shard " + c.shard;
  return out + " -o " + shell_quote(c.out_dir) + " --resume";
}

/// Names the first top-level difference between a journal's study and this one.
std::string identity_difference(const nlohmann::json& journal, const nlohmann::json& now) {
  if (journal.value("sweep", nlohmann::json()) != now.at("sweep")) {
    const auto text = [](const nlohmann::json& sweep) {
      std::vector<std::string> parts;
      for (const auto& a : sweep) parts.push_back(a.value("key", "?") + "=" + a.value("spec", "?"));
      return fmt::format("{}", fmt::join(parts, " "));
    };
    return fmt::format("the sweep differs (journal: {}; now: {})", text(journal.value("sweep", nlohmann::json::array())),
                       text(now.at("sweep")));
  }
  if (journal.value("shard", "") != now.at("shard")) {
    return fmt::format("the shard differs (journal: {}; now: {})", journal.value("shard", "?"),
                       now.at("shard").get<std::string>());
  }
  const nlohmann::json a = journal.value("config", nlohmann::json::object()).flatten();
  const nlohmann::json b = now.at("config").flatten();
  for (const auto& [key, value] : b.items()) {
    if (!a.contains(key) || a.at(key) != value) {
      std::string name = key.substr(1);  // a JSON pointer "/section/key"
      std::replace(name.begin(), name.end(), '/', '.');
      return fmt::format("the configuration differs at {} (journal: {}; now: {})", name,
                         a.contains(key) ? a.at(key).dump() : "absent", value.dump());
    }
  }
  return "the configuration differs";
}

/// "\r 12/27 points  3.4 points/s  ETA 0:04" on a terminal.
class ProgressLine {
 public:
  explicit ProgressLine(bool enabled) : enabled_(enabled), start_(std::chrono::steady_clock::now()) {}
  void update(std::size_t done, std::size_t total, std::size_t resumed) {
    if (!enabled_) return;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double rate = elapsed > 0.0 ? static_cast<double>(done - resumed) / elapsed : 0.0;
    const double eta = rate > 0.0 ? static_cast<double>(total - done) / rate : 0.0;
    const auto eta_s = static_cast<long>(std::lround(eta));
    std::cout << fmt::format("\r  {}/{} points  {:.3g} points/s  ETA {}:{:02}   ", done, total, rate, eta_s / 60,
                             eta_s % 60)
              << std::flush;
    shown_ = true;
  }
  void note(const std::string& text) {
    if (!enabled_) return;
    std::cout << "\r  " << text << std::string(30, ' ') << std::flush;
    shown_ = true;
  }
  void finish() {
    if (shown_) std::cout << "\r" << std::string(60, ' ') << "\r" << std::flush;
    shown_ = false;
  }

 private:
  bool enabled_;
  bool shown_{false};
  std::chrono::steady_clock::time_point start_;
};

/// Reads the finished points of a journal for this study; refuses a journal of another study.
std::vector<StudyPoint> resume_points(const std::filesystem::path& path, const nlohmann::json& identity,
                                      const StudySpec& spec) {
  const JournalContents contents = read_journal(path);
  const nlohmann::json journal_study = contents.header.value("study", nlohmann::json());
  if (journal_study != identity) {
    throw std::invalid_argument(fmt::format("--resume: '{}' is the journal of a different study: {}; rerun it with "
                                            "the same -c, --set and --sweep options, or use another -o directory",
                                            path.string(), identity_difference(journal_study, identity)));
  }
  std::map<std::size_t, StudyPoint> points;
  for (const nlohmann::json& record : contents.records) {
    StudyPoint p = point_from_json(record, spec.axes);
    if (p.index >= grid_size(spec.axes) || !spec.shard.holds(p.index)) throw std::runtime_error(fmt::format("'{}': point {} is not in this study", path.string(), p.index));
    points.emplace(p.index, std::move(p));
  }
  std::vector<StudyPoint> out;
  for (auto& [index, p] : points) out.push_back(std::move(p));
  return out;
}

/// The points an unfinished study in -o DIR already finished (none without a journal). Refuses a
/// journal without --resume, a journal of another study, and a DIR that is a file.
std::vector<StudyPoint> previous_points(const LinearizationCommand& c, const std::filesystem::path& journal_path,
                                        const nlohmann::json& identity, const StudySpec& spec) {
  const std::filesystem::path directory(c.out_dir);
  if (std::filesystem::exists(directory) && !std::filesystem::is_directory(directory)) {
    throw std::invalid_argument(fmt::format("-o {}: exists and is not a directory", c.out_dir));
  }
  if (!std::filesystem::exists(journal_path)) return {};
  if (!c.resume) {
    throw std::invalid_argument(fmt::format("-o {}: '{}' holds an unfinished study; add --resume to finish it, or "
                                            "remove the journal to start again",
                                            c.out_dir, journal_path.string()));
  }
  return resume_points(journal_path, identity, spec);
}

int report_stop(const std::string& where, const std::string& journal, const LinearizationCommand& c) {
  const int signal_number = interrupt_requested();
  std::cerr << fmt::format("activeaero: {} received, stopped {}; the finished points are kept in {}; to finish the "
                           "study, rerun with --resume:\n  {}\n",
                           signal_name(signal_number), where, journal, resume_command(c));
  return 128 + signal_number;
}

void print_result(const LinearizationStudy& study, const std::string& directory, const std::string& plot_problem,
                  bool json) {
  if (json) {
    nlohmann::json j = {{"summary", summary_json(study)}};
    if (study.envelope) j["envelope"] = envelope_json(*study.envelope);
    std::cout << j.dump(2) << '\n';
    return;
  }
  std::cout << study_text(study);
  std::cout << fmt::format("Wrote {0}/points.csv, {0}/points.json, {0}/summary.json, {0}/base_config.toml", directory);
  if (study.envelope) std::cout << fmt::format(", {}/envelope.json", directory);
  const std::string plot = study_plot_name(study);
  if (!plot.empty() && plot_problem.empty()) std::cout << fmt::format(", {}/{}", directory, plot);
  if (!plot_problem.empty() && study.spec.shard.whole()) std::cout << fmt::format(" (no plot: {})", plot_problem);
  std::cout << '\n';
}

}  // namespace

int run_linearization_command(const LinearizationCommand& c) {
  const Config base = load_config(c.config_files, c.assignments);
  StudySpec spec;
  for (const std::string& s : c.sweeps) spec.axes.push_back(parse_sweep(s));
  spec.threshold_pct = c.threshold_pct;
  spec.metric = c.metric;
  if (!c.shard.empty()) spec.shard = parse_shard(c.shard);
  const int jobs = default_jobs(c.jobs);
  if (c.out_dir.empty()) throw std::invalid_argument("study linearization needs -o DIR");
  const std::vector<std::size_t> points = study_points(base, spec);

  const std::filesystem::path directory(c.out_dir);
  const std::filesystem::path journal_path = directory / "journal.jsonl";
  const nlohmann::json identity = study_identity(base, spec);
  const bool have_journal = std::filesystem::exists(journal_path);
  std::vector<StudyPoint> done = previous_points(c, journal_path, identity, spec);
  std::filesystem::create_directories(directory);
  StudyJournal journal(journal_path, nlohmann::json{{"journal", "activeaero study linearization"}, {"study", identity}},
                       have_journal);
  const std::size_t resumed = done.size();
  if (c.resume && !c.json) {
    std::cout << (have_journal ? fmt::format("Resuming: {} of {} points already done ({})\n", resumed, points.size(),
                                             journal_path.string())
                               : fmt::format("No journal in {}: starting from the first point\n", c.out_dir));
  }
  ProgressLine progress(!c.json && ::isatty(STDOUT_FILENO) == 1);
  StudyCallbacks callbacks;
  callbacks.finished = [&journal, &spec](const StudyPoint& p) { journal.append(point_json(p, spec.axes)); };
  callbacks.progress = [&progress, resumed](std::size_t n, std::size_t total) { progress.update(n, total, resumed); };

  LinearizationStudy study;
  study.spec = spec;
  study.base = base;
  study.closed_loop = base.controller.type != ControllerType::kNone;
  study.points = run_points(base, spec, points, std::move(done), jobs, callbacks);
  progress.finish();
  if (interrupt_requested() != 0) {
    return report_stop(fmt::format("after {} of {} points", study.points.size(), points.size()), journal_path.string(), c);
  }
  try {
    if (spec.shard.whole()) {
      progress.note("refining the envelope by bisection ...");
      finish_study(study, jobs);
      progress.finish();
    }
    const std::string plot_problem = write_study(study, directory);
    journal.remove();
    print_result(study, c.out_dir, plot_problem, c.json);
  } catch (const Interrupted&) {
    return report_stop(fmt::format("while refining the envelope (all {} points are done)", points.size()),
                       journal_path.string(), c);
  } catch (const RunInterrupted& e) {
    return report_stop(fmt::format("{} (all {} points are done)", e.what(), points.size()), journal_path.string(), c);
  }
  return 0;
}

int run_merge_command(const std::vector<std::string>& directories, const std::string& out_dir, bool json) {
  std::vector<std::filesystem::path> paths(directories.begin(), directories.end());
  LinearizationStudy study;
  try {
    study = merge_shards(paths);
  } catch (const std::runtime_error& e) {
    throw std::invalid_argument(fmt::format("study merge: {}", e.what()));  // the shards given do not fit: bad input
  }
  finish_study(study, default_jobs(0));
  const std::string plot_problem = write_study(study, out_dir);
  print_result(study, out_dir, plot_problem, json);
  return 0;
}

}  // namespace aero::app
