#include "mergemu/config/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <streambuf>

namespace mergemu::config {
namespace {

std::string Reason(int error) { return std::strerror(error); }

// Whether `path` exists and is something other than a regular file (stat follows symlinks, so
// /dev/stdout is the pipe or terminal behind it).
bool IsStream(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode);
}

}  // namespace

// An output buffer over a descriptor that remembers the system's reason of the first failed
// write (std::ofstream keeps only a failbit), so a full disk is reported as such.
class AtomicFile::Buffer : public std::streambuf {
 public:
  explicit Buffer(int fd) : fd_(fd) { setp(data_.data(), data_.data() + data_.size()); }
  ~Buffer() override { (void)Close(/*sync=*/false); }
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;

  [[nodiscard]] int error() const { return error_; }
  // Flushes, with `sync` also to disk (fsync), and closes; false with error() set when any of
  // them failed.
  bool Close(bool sync) {
    if (fd_ < 0) return error_ == 0;
    const bool flushed = Drain();
    if (flushed && sync && ::fsync(fd_) != 0) error_ = errno;
    if (::close(fd_) != 0 && error_ == 0) error_ = errno;
    fd_ = -1;
    return flushed && error_ == 0;
  }
  [[nodiscard]] int fd() const { return fd_; }

 protected:
  int_type overflow(int_type c) override {
    if (!Drain()) return traits_type::eof();
    if (!traits_type::eq_int_type(c, traits_type::eof())) {
      *pptr() = traits_type::to_char_type(c);
      pbump(1);
    }
    return traits_type::not_eof(c);
  }
  int sync() override { return Drain() ? 0 : -1; }

 private:
  bool Drain() {
    if (error_ != 0 || fd_ < 0) return error_ == 0 && pbase() == pptr();
    const char* at = pbase();
    while (at < pptr()) {
      const ssize_t n = ::write(fd_, at, static_cast<std::size_t>(pptr() - at));
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        error_ = n < 0 ? errno : EIO;
        return false;
      }
      at += n;
    }
    setp(data_.data(), data_.data() + data_.size());
    return true;
  }

  int fd_;
  int error_{0};
  std::array<char, 64 * 1024> data_{};
};

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)), out_(nullptr) {
  int fd = -1;
  if (IsStream(path_)) {
    fd = ::open(path_.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd < 0) throw std::runtime_error("cannot write " + path_ + " (" + Reason(errno) + ")");
  } else {
    temp_path_ = path_ + ".tmp." + std::to_string(::getpid());
    guard_ = std::make_unique<TemporaryGuard>(temp_path_.c_str(), TemporaryGuard::Kind::kFile);
    fd = ::open(temp_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) {
      throw std::runtime_error("cannot write " + path_ + " (opening " + temp_path_ + ": " +
                               Reason(errno) + ")");
    }
  }
  buffer_ = std::make_unique<Buffer>(fd);
  out_.rdbuf(buffer_.get());
}

AtomicFile::~AtomicFile() {
  out_.rdbuf(nullptr);
  buffer_.reset();
  if (!committed_ && !temp_path_.empty()) ::unlink(temp_path_.c_str());
}

void SyncToDisk(const std::string& file) {
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error("cannot sync " + file + " (" + Reason(errno) + ")");
  const int rc = ::fsync(fd);
  const int error = errno;
  ::close(fd);
  if (rc != 0) throw std::runtime_error("writing " + file + " failed (" + Reason(error) + ")");
}

void AtomicFile::Commit() {
  const std::string written = temp_path_.empty() ? path_ : temp_path_;
  if (temp_path_.empty()) {
    out_.flush();
    if (buffer_->error() != 0)
      throw std::runtime_error("writing " + path_ + " failed (" + Reason(buffer_->error()) + ")");
    committed_ = true;
    return;
  }
  // Written, on disk, closed: only then does the rename make it the target.
  if (!buffer_->Close(/*sync=*/true)) {
    throw std::runtime_error("writing " + written + " failed (" + Reason(buffer_->error()) + ")");
  }
  if (std::rename(temp_path_.c_str(), path_.c_str()) != 0) {
    throw std::runtime_error("cannot rename " + temp_path_ + " to " + path_ + " (" + Reason(errno) +
                             ")");
  }
  committed_ = true;
  guard_.reset();
}

void WriteFileAtomically(const std::string& path, const std::string& content) {
  AtomicFile file(path);
  file.stream() << content;
  file.Commit();
}

}  // namespace mergemu::config
