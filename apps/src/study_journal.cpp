#include "aero/app/study_journal.hpp"

#include <fmt/format.h>

#include <fcntl.h>   // open (POSIX)
#include <unistd.h>  // write, fsync, close, truncate (POSIX)

#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace aero::app {

JournalContents read_journal(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(fmt::format("cannot read the study journal '{}'", path.string()));
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();
  JournalContents contents;
  std::size_t start = 0;
  std::size_t line = 0;
  while (start < text.size()) {
    const std::size_t end = text.find('\n', start);
    ++line;
    if (end == std::string::npos) {
      // Cut short by a kill during its write: never fsync'ed as complete, so never reported done.
      contents.dropped_torn_line = true;
      std::error_code ec;
      std::filesystem::resize_file(path, start, ec);
      if (ec) throw std::runtime_error(fmt::format("cannot truncate '{}': {}", path.string(), ec.message()));
      break;
    }
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(text.begin() + static_cast<std::ptrdiff_t>(start),
                                text.begin() + static_cast<std::ptrdiff_t>(end));
    } catch (const nlohmann::json::parse_error& e) {
      throw std::runtime_error(fmt::format("{}:{}: corrupt journal line ({})", path.string(), line, e.what()));
    }
    if (line == 1) {
      contents.header = std::move(j);
    } else {
      contents.records.push_back(std::move(j));
    }
    start = end + 1;
  }
  if (line == 0 || contents.header.is_null()) {
    throw std::runtime_error(fmt::format("'{}' is not a study journal (no header line)", path.string()));
  }
  return contents;
}

StudyJournal::StudyJournal(std::filesystem::path path, const nlohmann::json& header, bool append)
    : path_(std::move(path)) {
  const int flags = O_WRONLY | O_CREAT | O_CLOEXEC | (append ? O_APPEND : O_TRUNC);
  fd_ = ::open(path_.c_str(), flags, 0644);
  if (fd_ < 0) throw std::runtime_error(fmt::format("cannot open the study journal '{}': {}", path_.string(), std::strerror(errno)));
  if (!append) write_line(header.dump());
}

StudyJournal::~StudyJournal() {
  if (fd_ >= 0) ::close(fd_);
}

void StudyJournal::write_line(const std::string& text) {
  write_all(text + "\n");
  sync();
}

void StudyJournal::write_all(const std::string& line) {
  std::size_t done = 0;
  while (done < line.size()) {
    const ssize_t n = ::write(fd_, line.data() + done, line.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw std::runtime_error(fmt::format("cannot write the study journal '{}': {}", path_.string(), std::strerror(errno)));
    done += static_cast<std::size_t>(n);
  }
}

void StudyJournal::append(const nlohmann::json& record) {
  const std::string text = record.dump() + "\n";
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    write_all(text);
  }
  // Outside the lock, so one thread's fsync does not hold up another's write; when it returns,
  // this line (and any written before it) is on disk.
  sync();
}

void StudyJournal::sync() {
  if (::fsync(fd_) != 0) {
    throw std::runtime_error(fmt::format("cannot fsync the study journal '{}': {}", path_.string(), std::strerror(errno)));
  }
}

void StudyJournal::remove() {
  const std::lock_guard<std::mutex> lock(mutex_);
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  std::error_code ec;
  std::filesystem::remove(path_, ec);
}

}  // namespace aero::app
