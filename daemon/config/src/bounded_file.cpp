#include "mergemu/config/bounded_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <limits>

#include "mergemu/config/json_reader.hpp"

namespace mergemu::config {
namespace {

std::string KindOf(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

// An open descriptor, closed on destruction.
class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  [[nodiscard]] int get() const { return fd_; }

 private:
  int fd_;
};

std::string TooLarge(std::size_t limit_bytes) {
  return "a file of at most " + DescribeLimit(limit_bytes);
}

// Opens `file` without blocking (a FIFO without a writer would block a plain open) and checks
// that it is a regular file within the limit.
int OpenRegular(const std::string& what, const std::string& file, std::size_t limit_bytes) {
  const int fd = ::open(file.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    throw ConfigError(what, file, std::string("a readable file (") + std::strerror(errno) + ")");
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int error = errno;
    ::close(fd);
    throw ConfigError(what, file, std::string("a readable file (") + std::strerror(error) + ")");
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    throw ConfigError(what, file, "a regular file (it is " + KindOf(st.st_mode) + ")");
  }
  if (static_cast<std::uintmax_t>(st.st_size) > limit_bytes) {
    ::close(fd);
    throw ConfigError(what, file,
                      TooLarge(limit_bytes) + " (it has " + std::to_string(st.st_size) + " bytes)");
  }
  // Regular files never block; reads are plain blocking reads from here on.
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
  return fd;
}

// read(2) retried on EINTR; throws ConfigError with the system's reason on failure.
std::size_t ReadSome(int fd, char* data, std::size_t size, const std::string& what,
                     const std::string& file) {
  for (;;) {
    const ssize_t n = ::read(fd, data, size);
    if (n >= 0) return static_cast<std::size_t>(n);
    if (errno == EINTR) continue;
    throw ConfigError(what, file, std::string("a readable file (") + std::strerror(errno) + ")");
  }
}

// The start of the UTF-8 character holding byte `at` (backs up over continuation bytes,
// 10xxxxxx), so that a cut there splits no character.
std::size_t CharacterStart(std::string_view text, std::size_t at) {
  while (at > 0 && at < text.size() && (static_cast<unsigned char>(text[at]) & 0xC0) == 0x80) --at;
  return at;
}

// Control bytes as \xNN; everything else (UTF-8 included) as it is.
std::string Printable(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (c >= 0x20 && c != 0x7f) {
      out.push_back(ch);
      continue;
    }
    static constexpr char kHex[] = "0123456789abcdef";
    out += {'\\', 'x', kHex[c >> 4], kHex[c & 0xF]};
  }
  return out;
}

// At most max_bytes: the start and the end around " ... ", each cut at a space when one is near
// (within a quarter of its part), else on a character boundary.
std::string KeepEnds(const std::string& text, std::size_t max_bytes) {
  static constexpr std::string_view kGap = " ... ";
  if (text.size() <= max_bytes || max_bytes <= kGap.size() + 2) return text;
  const std::size_t room = max_bytes - kGap.size(), half = room / 2;
  std::size_t head = CharacterStart(text, half);
  if (const std::size_t space = text.rfind(' ', head);
      space != std::string::npos && space > half - half / 4) {
    head = space;
  }
  std::size_t tail = text.size() - (room - head);
  while (tail < text.size() && (static_cast<unsigned char>(text[tail]) & 0xC0) == 0x80) ++tail;
  if (const std::size_t space = text.find(' ', tail);
      space != std::string::npos && space + 1 - tail < (room - head) / 4) {
    tail = space + 1;
  }
  return text.substr(0, head) + std::string(kGap) + text.substr(tail);
}

}  // namespace

std::string DescribeLimit(std::size_t bytes) {
  const std::string exact = std::to_string(bytes) + " bytes";
  if (bytes >= (std::size_t{1} << 30) && bytes % (std::size_t{1} << 30) == 0)
    return std::to_string(bytes >> 30) + " GiB (" + exact + ")";
  if (bytes >= (std::size_t{1} << 20) && bytes % (std::size_t{1} << 20) == 0)
    return std::to_string(bytes >> 20) + " MiB (" + exact + ")";
  return exact;
}

std::string Excerpt(std::string_view text, std::size_t max_bytes) {
  if (text.size() <= max_bytes) return Printable(text);
  const std::size_t cut = CharacterStart(text, max_bytes);
  return Printable(text.substr(0, cut)) + "... (" + std::to_string(text.size()) + " bytes)";
}

std::string LibraryMessage(std::string_view what, std::size_t max_bytes) {
  // "[json.exception.parse_error.101] parse error at ...": the bracket says nothing to a user.
  if (!what.empty() && what.front() == '[') {
    const std::size_t close = what.find("] ");
    if (close != std::string_view::npos && close < 64) what.remove_prefix(close + 2);
  }
  std::string text;
  for (std::size_t at = 0; at < what.size();) {
    const std::size_t open = what.find('\'', at);
    if (open == std::string_view::npos) {
      text.append(what.substr(at));
      break;
    }
    std::size_t close = what.find('\'', open + 1);
    if (close == std::string_view::npos) close = what.size();
    const std::string_view token = what.substr(open + 1, close - open - 1);
    text.append(what.substr(at, open + 1 - at));
    if (token.size() > kQuotedTokenBytes) {
      const std::size_t cut = CharacterStart(token, kQuotedTokenBytes);
      text.append(token.substr(0, cut)).append("... (" + std::to_string(token.size()) + " bytes)");
    } else {
      text.append(token);
    }
    if (close < what.size()) text.push_back('\'');
    at = close + 1;
  }
  return Printable(KeepEnds(text, max_bytes));
}

std::string ReadBoundedFile(const std::string& what, const std::string& file,
                            std::size_t limit_bytes) {
  const Fd fd(OpenRegular(what, file, limit_bytes));
  std::string out;
  std::array<char, 64 * 1024> chunk{};
  for (;;) {
    const std::size_t n = ReadSome(fd.get(), chunk.data(), chunk.size(), what, file);
    if (n == 0) return out;
    if (out.size() + n > limit_bytes) {
      throw ConfigError(what, file, TooLarge(limit_bytes) + " (it grew beyond it while read)");
    }
    out.append(chunk.data(), n);
  }
}

std::string ReadFileTail(const std::string& what, const std::string& file, std::size_t max_bytes) {
  const Fd fd(OpenRegular(what, file, std::numeric_limits<std::size_t>::max()));
  struct stat st {};
  if (::fstat(fd.get(), &st) == 0 && static_cast<std::uintmax_t>(st.st_size) > max_bytes) {
    ::lseek(fd.get(), static_cast<off_t>(st.st_size - static_cast<off_t>(max_bytes)), SEEK_SET);
  }
  std::string out;
  std::array<char, 16 * 1024> chunk{};
  while (out.size() < max_bytes) {
    const std::size_t n = ReadSome(fd.get(), chunk.data(),
                                   std::min(chunk.size(), max_bytes - out.size()), what, file);
    if (n == 0) break;
    out.append(chunk.data(), n);
  }
  return out;
}

class BoundedFileStream::Buffer : public std::streambuf {
 public:
  Buffer(std::string what, std::string file, std::size_t limit_bytes)
      : what_(std::move(what)),
        file_(std::move(file)),
        fd_(OpenRegular(what_, file_, limit_bytes)),
        limit_(limit_bytes),
        left_(limit_bytes) {}

 protected:
  int_type underflow() override {
    if (gptr() < egptr()) return traits_type::to_int_type(*gptr());
    const std::size_t n = ReadSome(fd_.get(), data_.data(), data_.size(), what_, file_);
    if (n == 0) return traits_type::eof();
    if (n > left_) {
      throw ConfigError(what_, file_, TooLarge(limit_) + " (it grew beyond it while read)");
    }
    left_ -= n;
    setg(data_.data(), data_.data(), data_.data() + n);
    return traits_type::to_int_type(*gptr());
  }

 private:
  std::string what_;
  std::string file_;
  Fd fd_;
  std::size_t limit_;
  std::size_t left_;
  std::array<char, 64 * 1024> data_{};
};

BoundedFileStream::BoundedFileStream(const std::string& what, const std::string& file,
                                     std::size_t limit_bytes)
    : std::istream(nullptr), buffer_(std::make_unique<Buffer>(what, file, limit_bytes)) {
  rdbuf(buffer_.get());
  // A ConfigError thrown by the buffer is passed on instead of turned into a failed stream.
  exceptions(std::ios::badbit);
}

BoundedFileStream::~BoundedFileStream() = default;

LineRead ReadLine(std::istream& in, std::string* line, std::size_t limit_bytes) {
  line->clear();
  std::streambuf* buffer = in.rdbuf();
  using Traits = std::streambuf::traits_type;
  for (;;) {
    const Traits::int_type c = buffer->sgetc();
    if (Traits::eq_int_type(c, Traits::eof())) {
      in.setstate(std::ios::eofbit);
      return line->empty() ? LineRead::kEnd : LineRead::kLine;
    }
    if (Traits::to_char_type(c) == '\n') {
      buffer->sbumpc();
      return LineRead::kLine;
    }
    if (line->size() == limit_bytes) return LineRead::kTooLong;
    line->push_back(Traits::to_char_type(c));
    buffer->sbumpc();
  }
}

LineReader::LineReader(const std::string& what, const std::string& file, std::size_t limit_bytes)
    : file_(file), in_(what, file, limit_bytes) {}

bool LineReader::Next(std::string* line) {
  const LineRead read = ReadLine(in_, line);
  if (read == LineRead::kEnd) return false;
  ++number_;
  if (read == LineRead::kTooLong) {
    // Only the line's start was read: quote some of it, and not its (unknown) length.
    const std::string start = Excerpt(std::string_view(*line).substr(0, 40));
    throw ConfigError(file_ + ":" + std::to_string(number_), start + "...",
                      "a line of at most " + DescribeLimit(kInputLineLimitBytes));
  }
  return true;
}

void ForEachLine(const std::string& what, const std::string& file, std::size_t limit_bytes,
                 const std::function<void(const std::string&)>& line_fn) {
  LineReader lines(what, file, limit_bytes);
  for (std::string line; lines.Next(&line);) line_fn(line);
}

}  // namespace mergemu::config
