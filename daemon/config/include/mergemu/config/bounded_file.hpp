// Reading input files with a size limit, from regular files only. Every file the daemon and its
// subcommands read as input (config, weights, distributions, data sets, --input) goes through
// here, so a device (/dev/zero), a FIFO or a directory given by mistake is refused by name at
// once, instead of blocking forever or growing until memory runs out. The limits are documented
// in docs/reliability.md ("Bounded inputs").
#pragma once

#include <cstddef>
#include <functional>
#include <istream>
#include <memory>
#include <streambuf>
#include <string>
#include <string_view>

namespace mergemu::config {

// The limits. The shipped weights file is ~150 KB and a config ~3 KB, so each limit leaves a
// wide margin for real files while bounding what a wrong path can cost.
inline constexpr std::size_t kConfigFileLimitBytes = std::size_t{1} << 20;         // 1 MiB
inline constexpr std::size_t kWeightsFileLimitBytes = std::size_t{16} << 20;       // 16 MiB
inline constexpr std::size_t kDistributionsFileLimitBytes = std::size_t{1} << 20;  // 1 MiB
inline constexpr std::size_t kDataFileLimitBytes = std::size_t{1} << 30;           // 1 GiB
inline constexpr std::size_t kInputLineLimitBytes = std::size_t{1} << 20;          // 1 MiB
// A run's or a batch's JSON document (summary.json, comparison.json): an hour's summary is
// ~0.5 MB. A run's line files (merges.jsonl, trajectories.csv) are data files (1 GiB).
inline constexpr std::size_t kRunDocumentLimitBytes = std::size_t{64} << 20;  // 64 MiB
// Of a failed run's stderr.log only the end is read, so any size is fine.
inline constexpr std::size_t kLogTailBytes = std::size_t{64} << 10;  // 64 KiB
// Offending values are quoted up to this many bytes.
inline constexpr std::size_t kQuotedLimitBytes = 120;
// A JSON library's message is kept up to this many bytes (its start and its end), a token it
// quotes up to kQuotedTokenBytes.
inline constexpr std::size_t kLibraryMessageLimitBytes = 160;
inline constexpr std::size_t kQuotedTokenBytes = 32;

// "1 MiB (1048576 bytes)".
[[nodiscard]] std::string DescribeLimit(std::size_t bytes);

// `text` whole when at most `max_bytes`, else its first max_bytes (cut on a UTF-8 character
// boundary) followed by "... (N bytes)". Control bytes (below 0x20, and 0x7f) are written as
// \xNN, so a quoted NUL or line feed cannot break the one-line message or the terminal.
[[nodiscard]] std::string Excerpt(std::string_view text, std::size_t max_bytes = kQuotedLimitBytes);

// A JSON library's exception message as a user reads it: without the library's own prefix
// ("[json.exception.parse_error.101] "), every quoted token ('...') longer than
// kQuotedTokenBytes cut to its start (a 500 kB number), and, when still longer than max_bytes,
// its start (where: line and column) and its end (what was found and what was expected) kept
// around " ... ". Control bytes as in Excerpt.
[[nodiscard]] std::string LibraryMessage(std::string_view what,
                                         std::size_t max_bytes = kLibraryMessageLimitBytes);

// The contents of `file`. Throws ConfigError("<what> = <file>: expected ...") when it cannot be
// opened (with the system's reason), is not a regular file (a directory, FIFO, device or socket,
// named as such), or holds more than `limit_bytes`. `what` names the input: "config file".
[[nodiscard]] std::string ReadBoundedFile(const std::string& what, const std::string& file,
                                          std::size_t limit_bytes);

// A regular file opened for reading as a stream, for inputs read line by line. Opening checks
// as ReadBoundedFile does; reading more than `limit_bytes` (a file that grows while read) throws
// ConfigError from the read that crosses it (the stream's exceptions include badbit).
class BoundedFileStream : public std::istream {
 public:
  BoundedFileStream(const std::string& what, const std::string& file, std::size_t limit_bytes);
  ~BoundedFileStream() override;
  BoundedFileStream(const BoundedFileStream&) = delete;
  BoundedFileStream& operator=(const BoundedFileStream&) = delete;

  class Buffer;

 private:
  std::unique_ptr<Buffer> buffer_;
};

// The last `max_bytes` of `file` (all of it when smaller): for a log whose end is quoted.
// Throws ConfigError as ReadBoundedFile does when it cannot be opened or is not a regular file;
// its size is not limited.
[[nodiscard]] std::string ReadFileTail(const std::string& what, const std::string& file,
                                       std::size_t max_bytes);

enum class LineRead { kLine, kEnd, kTooLong };

// std::getline with a limit: reads up to '\n' (not stored; a trailing '\r' is kept) into *line.
// kTooLong when the line holds more than `limit_bytes` (*line then holds its first limit_bytes
// and the rest stays unread); kEnd when nothing was left to read.
[[nodiscard]] LineRead ReadLine(std::istream& in, std::string* line,
                                std::size_t limit_bytes = kInputLineLimitBytes);

// The lines of `file`, opened as BoundedFileStream with `limit_bytes` (a trailing '\r' kept). A
// line over kInputLineLimitBytes throws ConfigError: "FILE:N = <its start>...: expected a line
// of at most 1 MiB (1048576 bytes)".
class LineReader {
 public:
  LineReader(const std::string& what, const std::string& file, std::size_t limit_bytes);
  // The next line into *line; false at the end of the file.
  [[nodiscard]] bool Next(std::string* line);

 private:
  std::string file_;
  BoundedFileStream in_;
  std::size_t number_{0};
};

// Calls `line_fn` with each line of `file`, read by a LineReader.
void ForEachLine(const std::string& what, const std::string& file, std::size_t limit_bytes,
                 const std::function<void(const std::string&)>& line_fn);

}  // namespace mergemu::config
