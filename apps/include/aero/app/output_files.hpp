// Output files that are written whole or not at all.
//
// Each file is first written under a hidden temporary name in the target directory; `commit()`
// renames them all into place. If the set is destroyed without a commit (an error was thrown),
// the temporaries are removed, and so is the directory if this object created it. A reader thus
// never sees a partial CSV, and a failed run leaves nothing behind.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace aero::app {

class OutputFileSet {
 public:
  /// Creates `directory` if needed; throws std::runtime_error naming it if that fails.
  explicit OutputFileSet(std::filesystem::path directory);
  ~OutputFileSet();
  OutputFileSet(const OutputFileSet&) = delete;
  OutputFileSet& operator=(const OutputFileSet&) = delete;

  /// Writes `content` to the temporary of `name`; throws std::runtime_error on an I/O error.
  void write(const std::string& name, const std::string& content);
  /// Reserves the temporary path of `name` for a file produced by another program (gnuplot).
  [[nodiscard]] std::filesystem::path reserve(const std::string& name);
  /// Path under which `name` is staged until commit (for tools that read a staged file).
  [[nodiscard]] std::filesystem::path staged_path(const std::string& name) const;
  /// Renames every staged file to its final name.
  void commit();

  [[nodiscard]] const std::filesystem::path& directory() const { return directory_; }

 private:
  std::filesystem::path directory_;
  bool created_directory_{false};
  bool committed_{false};
  std::vector<std::string> names_;
};

/// Runs gnuplot on `script` (which sets its own output to `png_path`): writes it next to the PNG
/// as PNG.gp, runs it, removes it. Returns "" on success, else why there is no plot ("gnuplot not
/// found", "gnuplot failed (exit status N)", with the partial PNG removed). Throws
/// std::runtime_error when the script cannot be written. The one gnuplot runner of every plot.
[[nodiscard]] std::string render_gnuplot(const std::string& script, const std::filesystem::path& png_path);

/// Renders `csv_path` (column 1 = t_s) to `png_path` with gnuplot: a traction panel and a flap
/// angle panel, each with the given (column, legend) pairs. Returns an empty string on success, else why no plot was made (gnuplot missing
/// or failed); never throws.
[[nodiscard]] std::string plot_response(const std::filesystem::path& csv_path, const std::filesystem::path& png_path,
                                        const std::vector<std::pair<std::string, std::string>>& traction_columns,
                                        const std::vector<std::pair<std::string, std::string>>& alpha_columns,
                                        const std::string& title);

}  // namespace aero::app
