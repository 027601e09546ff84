#include "aero/app/output_files.hpp"

#include <fmt/format.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <system_error>

namespace aero::app {

namespace fs = std::filesystem;

OutputFileSet::OutputFileSet(fs::path directory) : directory_(std::move(directory)) {
  std::error_code ec;
  if (!fs::exists(directory_, ec)) {
    fs::create_directories(directory_, ec);
    if (ec) throw std::runtime_error(fmt::format("cannot create output directory '{}': {}", directory_.string(), ec.message()));
    created_directory_ = true;
  } else if (!fs::is_directory(directory_, ec)) {
    throw std::runtime_error(fmt::format("output path '{}' exists and is not a directory", directory_.string()));
  }
}

OutputFileSet::~OutputFileSet() {
  if (committed_) return;
  std::error_code ec;
  for (const auto& name : names_) fs::remove(staged_path(name), ec);
  if (created_directory_ && fs::is_empty(directory_, ec)) fs::remove(directory_, ec);
}

fs::path OutputFileSet::staged_path(const std::string& name) const { return directory_ / ("." + name + ".partial"); }

fs::path OutputFileSet::reserve(const std::string& name) {
  names_.push_back(name);
  return staged_path(name);
}

void OutputFileSet::write(const std::string& name, const std::string& content) {
  const fs::path path = reserve(name);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << content;
  out.close();
  if (!out) throw std::runtime_error(fmt::format("cannot write '{}'", (directory_ / name).string()));
}

void OutputFileSet::commit() {
  for (const auto& name : names_) {
    std::error_code ec;
    if (!fs::exists(staged_path(name), ec)) continue;  // a reserved file that its producer did not make
    fs::rename(staged_path(name), directory_ / name, ec);
    if (ec) throw std::runtime_error(fmt::format("cannot move '{}' into place: {}", (directory_ / name).string(), ec.message()));
  }
  committed_ = true;
}

std::string plot_response(const fs::path& csv_path, const fs::path& png_path,
                          const std::vector<std::pair<std::string, std::string>>& traction_columns,
                          const std::vector<std::pair<std::string, std::string>>& alpha_columns,
                          const std::string& title) {
  const auto plot_list = [&csv_path](const std::vector<std::pair<std::string, std::string>>& columns) {
    std::string plots;
    for (const auto& [column, label] : columns) {
      if (!plots.empty()) plots += ", ";
      // One colour per plant in both panels; the demand dashed black.
      const std::string style = label.find("demand") != std::string::npos ? "lc rgb '#000000' dt 2"
                                : label.find("nonlinear") != std::string::npos ? "lc rgb '#c0392b'"
                                                                                : "lc rgb '#2471a3'";
      plots += fmt::format("'{}' using 't_s':'{}' with lines lw 2 {} title '{}'", csv_path.string(), column, style,
                           label);
    }
    return plots;
  };
  const std::string script = fmt::format(
      "set terminal pngcairo size 1100,800 font 'Sans,10'\n"
      "set output '{png}'\n"
      "set datafile separator ','\n"
      "set key autotitle columnhead\n"
      "set multiplot layout 2,1 title '{title}'\n"
      "set grid\n"
      "set ylabel 'additional traction [N]'\n"
      "set key bottom right\n"
      "plot {traction}\n"
      "set xlabel 'time [s]'\n"
      "set ylabel 'flap angle [rad]'\n"
      "set key bottom right\n"
      "plot {alpha}\n"
      "unset multiplot\n",
      fmt::arg("png", png_path.string()), fmt::arg("title", title), fmt::arg("traction", plot_list(traction_columns)),
      fmt::arg("alpha", plot_list(alpha_columns)));
  try {
    return render_gnuplot(script, png_path);
  } catch (const std::runtime_error& e) {
    return e.what();  // never throws: the CSV and JSON are written without the plot
  }
}

std::string render_gnuplot(const std::string& script, const fs::path& png_path) {
  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0) return "gnuplot not found";
  const fs::path script_path = png_path.string() + ".gp";
  {
    std::ofstream out(script_path);
    out << script;
    if (!out) throw std::runtime_error(fmt::format("cannot write '{}'", script_path.string()));
  }
  const int rc = std::system(fmt::format("gnuplot '{}' >/dev/null 2>&1", script_path.string()).c_str());
  std::error_code ec;
  fs::remove(script_path, ec);
  if (rc != 0) {
    fs::remove(png_path, ec);
    return fmt::format("gnuplot failed (exit status {})", rc);
  }
  return {};
}

}  // namespace aero::app
