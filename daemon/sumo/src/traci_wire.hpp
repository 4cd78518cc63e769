// The TraCI wire format (SUMO's TraCI protocol, API version 20 in SUMO 1.15), written and read
// strictly: every length is checked against what was received and what is allowed before a byte
// is trusted, so no answer from a peer can overrun a buffer, allocate without bound or abort.
//
// A message is a 4-byte big-endian total length (counting itself) and a sequence of commands.
// A command is a length byte counting itself (or 0 and a 4-byte length counting those 5 bytes),
// a command id and its payload. Integers and doubles are big-endian; a string is a 4-byte length
// and its bytes. No SUMO or Asio header here.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace mergemu::sumo::detail::traci {

// The largest answer accepted (a step's subscription answer for thousands of vehicles is well
// under 1 MiB); a length beyond it is a malformed answer, not an allocation.
inline constexpr std::size_t kMaxMessageBytes = std::size_t{64} << 20;
// TraCI's result types of a status answer.
inline constexpr int kResultOk = 0x00;
inline constexpr int kResultNotImplemented = 0x01;
inline constexpr int kResultError = 0xff;

// Builds a message: commands appended with their length fields, then Finish() prepends the total.
class Writer {
 public:
  void Ubyte(int value) { body_.push_back(static_cast<char>(value & 0xff)); }
  void Int(std::int32_t value);
  void Double(double value);
  void String(std::string_view value);
  void StringList(const std::vector<std::string>& values);
  [[nodiscard]] std::size_t size() const { return body_.size(); }
  [[nodiscard]] const std::string& bytes() const { return body_; }
  void Clear() { body_.clear(); }

 private:
  std::string body_;
};

// Appends one command (id and payload) with its short or extended length field.
void AppendCommand(std::string* out, int command_id, std::string_view payload);
// The message around `commands`: the 4-byte total length, then the commands.
[[nodiscard]] std::string Frame(std::string_view commands);
// The total length announced by a message's first 4 bytes.
[[nodiscard]] std::uint32_t ReadLength(const unsigned char* four_bytes);

// Reads a received message body. Every read checks the remaining bytes; after the first failure
// ok() is false, every later read fails, and error() says what was expected where.
class Reader {
 public:
  explicit Reader(std::string_view bytes) : data_(bytes) {}
  bool Ubyte(int* value);
  bool Int(std::int32_t* value);
  bool Double(double* value);
  bool String(std::string* value);
  bool StringList(std::vector<std::string>* values);
  // Skips one value of TraCI type `type` (any type SUMO 1.15 answers with); false if unknown.
  bool SkipValue(int type);
  bool Skip(std::size_t bytes);
  [[nodiscard]] std::size_t position() const { return position_; }
  [[nodiscard]] std::size_t remaining() const { return data_.size() - position_; }
  [[nodiscard]] bool ok() const { return error_.empty(); }
  [[nodiscard]] const std::string& error() const { return error_; }
  bool Fail(const std::string& what);

 private:
  bool Need(std::size_t bytes, const char* what);
  std::string_view data_;
  std::size_t position_{0};
  std::string error_;
};

// One command of an answer: its id, and where its payload starts and ends in the message.
struct CommandHead {
  int id{0};
  std::size_t end{0};  // Position just past the command.
};
// Reads a command's length field and id; fails on a length that does not fit the command's
// own header or runs past the message.
bool ReadCommandHead(Reader& in, CommandHead* head);
// Moves to the end of a command whose payload was read, failing if more was read than it holds.
bool FinishCommand(Reader& in, const CommandHead& head);

// A status answer: the command it answers, its result type and description.
struct StatusAnswer {
  int command{0};
  int result{kResultOk};
  std::string description;
};
// Reads one status answer and checks it answers `command`.
bool ReadStatus(Reader& in, int command, StatusAnswer* status);

// getVersion's answer: status then [id 0x00][int api version][string "SUMO x.y.z"].
struct VersionAnswer {
  int api_version{0};
  std::string version;
};
bool ReadVersion(Reader& in, VersionAnswer* version);

}  // namespace mergemu::sumo::detail::traci
