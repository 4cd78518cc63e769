#include "mergemu/config/bounded_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>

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
  if (text.size() <= max_bytes) return std::string(text);
  std::size_t cut = max_bytes;
  // Back up over UTF-8 continuation bytes (10xxxxxx) so no character is split.
  while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;
  return std::string(text.substr(0, cut)) + "... (" + std::to_string(text.size()) + " bytes)";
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

}  // namespace mergemu::config
