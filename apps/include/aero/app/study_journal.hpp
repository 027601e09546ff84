// The journal of a long study: an append-only file of JSON lines in the study's directory, one
// line per finished point, each written with one write(2) and fsync'ed before the next point is
// reported, so a study killed at any moment (SIGINT, SIGTERM, kill -9, a node lost) keeps every
// point that finished. The first line identifies the study (its sweep and configuration); a resume
// with a different one is refused. A last line cut short by the kill is dropped (and truncated
// away) on reading; any other unreadable line is an error.
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

namespace aero::app {

/// What a journal holds: its header and the finished records, in the order they finished.
struct JournalContents {
  nlohmann::json header;
  std::vector<nlohmann::json> records;
  bool dropped_torn_line{false};  ///< The last line was incomplete (killed mid-write) and was dropped.
};

/// Reads `path`; truncates an incomplete last line away so appends continue on a clean line.
/// Throws std::runtime_error naming the file and line of a corrupt entry.
[[nodiscard]] JournalContents read_journal(const std::filesystem::path& path);

/// An open journal for appending; thread-safe (one mutex around each line's write; the fsync
/// after it outside the lock).
class StudyJournal {
 public:
  /// Creates `path` with `header` as its first line (truncating any old file), or, with
  /// `append`, opens an existing journal for appending. Throws std::runtime_error on I/O errors.
  StudyJournal(std::filesystem::path path, const nlohmann::json& header, bool append);
  ~StudyJournal();
  StudyJournal(const StudyJournal&) = delete;
  StudyJournal& operator=(const StudyJournal&) = delete;

  /// Appends `record` as one line and fsyncs it. Throws std::runtime_error on an I/O error.
  void append(const nlohmann::json& record);
  /// Closes and deletes the journal (the study's outputs now hold everything it held).
  void remove();
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

 private:
  void write_line(const std::string& line);  ///< write_all + sync.
  void write_all(const std::string& bytes);
  void sync();
  std::filesystem::path path_;
  int fd_{-1};
  std::mutex mutex_;
};

}  // namespace aero::app
