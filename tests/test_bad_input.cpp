// The driver on a few hundred generated bad inputs, as a careless or unlucky user would give them:
// extreme or malformed values on every configuration key, mutated copies of
// configs/high-fidelity.toml, odd output paths. For each case, either the run succeeds (exit 0,
// exactly the three output files, a summary.json that parses, a rectangular timeseries.csv whose
// non-finite values are flagged by warnings) or it fails cleanly (exit 1 or 2, a message naming
// what went wrong, no output directory left behind), within the time bound. The cases come from a
// fixed seed, so a failure is reproducible: the test names the case and its command line.
#include "aero/app/config.hpp"

#include <catch2/catch.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace fs = std::filesystem;
using aero::ParameterKind;

namespace {

struct Case {
  std::string name;
  std::vector<std::string> args;  ///< After the executable; "{out}" is replaced by the case's output dir.
  bool fresh_output{true};        ///< The output dir does not exist before the run (checked after a failure).
};

struct Outcome {
  int exit_code{-1};
  int signal{0};
  bool timed_out{false};
  double seconds{0.0};
  std::string output;  ///< stdout + stderr
};

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Runs `exe args…` with stdout and stderr to a file, killing it after `limit_s`.
Outcome run(const std::string& exe, const std::vector<std::string>& args, const fs::path& log, double limit_s) {
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    std::vector<char*> argv{const_cast<char*>(exe.c_str())};
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(exe.c_str(), argv.data());
    _exit(127);
  }
  Outcome o;
  int status = 0;
  while (waitpid(pid, &status, WNOHANG) == 0) {
    o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (o.seconds > limit_s) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      o.timed_out = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (WIFEXITED(status)) o.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) o.signal = WTERMSIG(status);
  o.output = read_file(log);
  return o;
}

/// Values that probe a key of this kind: out of bounds, non-finite, malformed, wrong type.
std::vector<std::string> probes(const aero::ParameterDescriptor<aero::app::Config>& d) {
  std::vector<std::string> v{"nan", "inf", "-inf", "\"text\"", "", "1e400", "[1, 2]", "0x10", "1 2"};
  if (d.kind == ParameterKind::kNumber || d.kind == ParameterKind::kNumberOrAuto || d.kind == ParameterKind::kInteger) {
    for (const char* x : {"0", "-1", "1e-300", "-1e-300", "1e300", "-1e300", "3.5", "1e9", "-0"}) v.emplace_back(x);
    if (std::isfinite(d.bounds.min)) v.push_back(fmt::format("{:.17g}", d.bounds.min));
    if (std::isfinite(d.bounds.max)) v.push_back(fmt::format("{:.17g}", d.bounds.max));
  }
  if (d.kind == ParameterKind::kBool) v.insert(v.end(), {"true", "false", "yes", "1"});
  if (d.kind == ParameterKind::kChoice) {
    v.insert(v.end(), d.choices.begin(), d.choices.end());
    v.emplace_back("\"bogus\"");
  }
  return v;
}

/// 1–3 --set overrides (a short run unless the case is one of every tenth, kept at 3 s).
Case override_case(std::mt19937_64& rng, int index) {
  const auto& keys = aero::app::config_descriptors();
  Case c{fmt::format("set-{}", index), {"simulate"}};
  const int n = 1 + static_cast<int>(rng() % 3);
  for (int i = 0; i < n; ++i) {
    // The first override walks the keys in order, so every key is probed; the others are random.
    const auto& d = keys[i == 0 ? static_cast<std::size_t>(index) % keys.size() : rng() % keys.size()];
    const std::vector<std::string> values = probes(d);
    c.args.insert(c.args.end(), {"--set", d.key + "=" + values[rng() % values.size()]});
  }
  if (index % 10 != 0) c.args.insert(c.args.end(), {"--set", "scenario.t_end_s=0.3"});
  c.args.insert(c.args.end(), {"-o", "{out}"});
  return c;
}

/// configs/high-fidelity.toml with one mutation: a line dropped, duplicated or garbled, a value
/// replaced, the file cut at a random byte.
std::string mutate(const std::string& text, std::mt19937_64& rng) {
  std::vector<std::string> lines;
  std::stringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  const std::size_t at = rng() % lines.size();
  static const std::vector<std::string> garbage{"= 1", "[[", "x = ", "\"", "speed_m_per_s = 1e999", "\x01\xff", "[aero"};
  switch (rng() % 5) {
    case 0: lines.erase(lines.begin() + static_cast<std::ptrdiff_t>(at)); break;
    case 1: lines.insert(lines.begin() + static_cast<std::ptrdiff_t>(at), lines[at]); break;
    case 2: lines[at] += garbage[rng() % garbage.size()]; break;
    case 3: {
      const std::size_t eq = lines[at].find('=');
      if (eq != std::string::npos) lines[at] = lines[at].substr(0, eq + 1) + " " + garbage[rng() % garbage.size()];
      break;
    }
    default: {
      std::string joined;
      for (const auto& l : lines) joined += l + "\n";
      return joined.substr(0, rng() % joined.size());
    }
  }
  std::string joined;
  for (const auto& l : lines) joined += l + "\n";
  return joined;
}

/// Output paths a user might give: inside a regular file, unwritable, empty, very long, with spaces.
std::vector<Case> path_cases(const fs::path& root) {
  const fs::path file = root / "a-regular-file";
  std::ofstream(file) << "not a directory\n";
  const std::string long_name(300, 'x');
  return {
      {"path-inside-file", {"simulate", "--set", "scenario.t_end_s=0.2", "-o", (file / "out").string()}, false},
      {"path-is-file", {"simulate", "--set", "scenario.t_end_s=0.2", "-o", file.string()}, false},
      {"path-proc", {"simulate", "--set", "scenario.t_end_s=0.2", "-o", "/proc/activeaero-out"}, false},
      {"path-empty", {"simulate", "--set", "scenario.t_end_s=0.2", "-o", ""}, false},
      {"path-long-component", {"simulate", "--set", "scenario.t_end_s=0.2", "-o", (root / long_name).string()}, false},
      {"path-spaces", {"simulate", "--set", "scenario.t_end_s=0.2", "-o", "{out} with spaces"}},
      {"path-nested", {"simulate", "--set", "scenario.t_end_s=0.2", "-o", "{out}/a/b/c"}},
  };
}

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream s(line);
  for (std::string cell; std::getline(s, cell, ',');) cells.push_back(cell);
  return cells;
}

/// A successful run's outputs are complete and consistent.
void check_outputs(const fs::path& dir) {
  REQUIRE(fs::is_regular_file(dir / "timeseries.csv"));
  REQUIRE(fs::is_regular_file(dir / "summary.json"));
  REQUIRE(fs::is_regular_file(dir / "response.png"));
  const nlohmann::json summary = nlohmann::json::parse(read_file(dir / "summary.json"));
  REQUIRE(summary.contains("runs"));
  std::stringstream csv(read_file(dir / "timeseries.csv"));
  std::string line;
  std::getline(csv, line);
  const std::size_t columns = split_csv_line(line).size();
  bool non_finite = false;
  std::size_t rows = 0;
  while (std::getline(csv, line)) {
    const auto cells = split_csv_line(line);
    REQUIRE(cells.size() == columns);
    for (const auto& cell : cells) non_finite = non_finite || !std::isfinite(std::stod(cell));
    ++rows;
  }
  CHECK(rows == summary.at("samples").get<std::size_t>());
  if (non_finite) CHECK_FALSE(summary.at("warnings").empty());  // never silent nonsense
}

}  // namespace

TEST_CASE("generated bad inputs give a valid result or a clean error, in bounded time", "[bad-input]") {
  const std::string exe = AERO_DRIVER;
  const int n_cases = AERO_BAD_INPUT_CASES;
  const double limit_s = AERO_BAD_INPUT_LIMIT_S;
  const fs::path root = fs::temp_directory_path() / fmt::format("activeaero-bad-input-{}", getpid());
  fs::remove_all(root);
  fs::create_directories(root);
  const std::string base = read_file(fs::path(AERO_SOURCE_DIR) / "configs" / "high-fidelity.toml");

  std::mt19937_64 rng(20261215);  // fixed: the same cases every run
  std::vector<Case> cases = path_cases(root);
  int overrides = 0;
  for (int i = 0; static_cast<int>(cases.size()) < n_cases; ++i) {
    if (i % 3 == 2) {
      const fs::path file = root / fmt::format("mutated-{}.toml", i);
      std::ofstream(file, std::ios::binary) << mutate(base, rng);
      cases.push_back({fmt::format("mutated-{}", i), {"simulate", "-c", file.string(), "-o", "{out}"}});
    } else {
      cases.push_back(override_case(rng, overrides++));
    }
  }

  double slowest = 0.0;
  int succeeded = 0;
  for (std::size_t k = 0; k < cases.size(); ++k) {
    Case c = cases[k];
    const fs::path out = root / fmt::format("out-{}", k);
    std::string out_arg;
    for (std::size_t i = 0; i < c.args.size(); ++i) {
      if (const auto p = c.args[i].find("{out}"); p != std::string::npos) c.args[i].replace(p, 5, out.string());
      if (i > 0 && c.args[i - 1] == "-o") out_arg = c.args[i];
    }
    std::string command = "activeaero";
    for (const auto& a : c.args) command += " '" + a + "'";
    INFO("case " << c.name << ": " << command);
    const Outcome o = run(exe, c.args, root / "log.txt", limit_s);
    INFO("exit " << o.exit_code << ", signal " << o.signal << ", " << o.seconds << " s\n" << o.output);
    slowest = std::max(slowest, o.seconds);
    REQUIRE_FALSE(o.timed_out);
    REQUIRE(o.signal == 0);
    if (o.exit_code == 0) {
      ++succeeded;
      REQUIRE_FALSE(out_arg.empty());
      check_outputs(out_arg);
    } else {
      CHECK((o.exit_code == 1 || o.exit_code == 2));
      CHECK(o.output.find("activeaero") != std::string::npos);
      if (c.fresh_output) CHECK_FALSE(fs::exists(out_arg));
    }
  }
  WARN(fmt::format("{} cases, {} succeeded, slowest {:.2f} s (bound {} s)", cases.size(), succeeded, slowest, limit_s));
  fs::remove_all(root);
}
