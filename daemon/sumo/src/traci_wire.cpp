#include "traci_wire.hpp"

#include <bit>
#include <cstring>

namespace mergemu::sumo::detail::traci {
namespace {

// TraCI value types (SUMO's TraCIConstants.h), for skipping values nobody asked for.
constexpr int kTypePositionLonLat = 0x00;
constexpr int kTypePosition2d = 0x01;
constexpr int kTypePositionLonLatAlt = 0x02;
constexpr int kTypePosition3d = 0x03;
constexpr int kTypePositionRoadmap = 0x04;
constexpr int kTypeBoundingBox = 0x05;
constexpr int kTypePolygon = 0x06;
constexpr int kTypeUbyte = 0x07;
constexpr int kTypeByte = 0x08;
constexpr int kTypeInteger = 0x09;
constexpr int kTypeDouble = 0x0b;
constexpr int kTypeString = 0x0c;
constexpr int kTypeStringList = 0x0e;
constexpr int kTypeCompound = 0x0f;
constexpr int kTypeDoubleList = 0x10;
constexpr int kTypeColor = 0x11;
constexpr int kMaxCompoundDepth = 8;

void PutBigEndian(std::string* out, std::uint64_t value, int bytes) {
  for (int k = bytes - 1; k >= 0; --k) out->push_back(static_cast<char>((value >> (8 * k)) & 0xff));
}

std::string Hex(int value) {
  static const char* digits = "0123456789abcdef";
  std::string text = "0x";
  text += digits[(value >> 4) & 0xf];
  text += digits[value & 0xf];
  return text;
}

}  // namespace

void Writer::Int(std::int32_t value) { PutBigEndian(&body_, static_cast<std::uint32_t>(value), 4); }

void Writer::Double(double value) { PutBigEndian(&body_, std::bit_cast<std::uint64_t>(value), 8); }

void Writer::String(std::string_view value) {
  Int(static_cast<std::int32_t>(value.size()));
  body_.append(value);
}

void Writer::StringList(const std::vector<std::string>& values) {
  Int(static_cast<std::int32_t>(values.size()));
  for (const std::string& v : values) String(v);
}

void AppendCommand(std::string* out, int command_id, std::string_view payload) {
  const std::size_t short_length = 2 + payload.size();
  if (short_length <= 255) {
    out->push_back(static_cast<char>(short_length));
  } else {
    out->push_back(0);
    PutBigEndian(out, 6 + payload.size(), 4);
  }
  out->push_back(static_cast<char>(command_id));
  out->append(payload);
}

std::string Frame(std::string_view commands) {
  std::string message;
  message.reserve(4 + commands.size());
  PutBigEndian(&message, 4 + commands.size(), 4);
  message.append(commands);
  return message;
}

std::uint32_t ReadLength(const unsigned char* b) {
  return (std::uint32_t{b[0]} << 24) | (std::uint32_t{b[1]} << 16) | (std::uint32_t{b[2]} << 8) |
         std::uint32_t{b[3]};
}

bool Reader::Fail(const std::string& what) {
  if (error_.empty()) error_ = what + " at byte " + std::to_string(position_);
  return false;
}

bool Reader::Need(std::size_t bytes, const char* what) {
  if (!ok()) return false;
  if (remaining() < bytes) {
    return Fail(std::string("expected ") + what + " (" + std::to_string(bytes) +
                " bytes), the answer ends after " + std::to_string(remaining()));
  }
  return true;
}

bool Reader::Ubyte(int* value) {
  if (!Need(1, "a byte")) return false;
  *value = static_cast<unsigned char>(data_[position_++]);
  return true;
}

bool Reader::Int(std::int32_t* value) {
  if (!Need(4, "an integer")) return false;
  *value = static_cast<std::int32_t>(
      ReadLength(reinterpret_cast<const unsigned char*>(data_.data() + position_)));
  position_ += 4;
  return true;
}

bool Reader::Double(double* value) {
  if (!Need(8, "a double")) return false;
  std::uint64_t bits = 0;
  for (int k = 0; k < 8; ++k) bits = (bits << 8) | static_cast<unsigned char>(data_[position_ + k]);
  position_ += 8;
  *value = std::bit_cast<double>(bits);
  return true;
}

bool Reader::String(std::string* value) {
  std::int32_t length = 0;
  if (!Int(&length)) return false;
  if (length < 0) return Fail("a string length of " + std::to_string(length));
  if (!Need(static_cast<std::size_t>(length), "a string's bytes")) return false;
  value->assign(data_.data() + position_, static_cast<std::size_t>(length));
  position_ += static_cast<std::size_t>(length);
  return true;
}

bool Reader::StringList(std::vector<std::string>* values) {
  std::int32_t count = 0;
  if (!Int(&count)) return false;
  // Each string takes at least its 4-byte length: a count beyond that is a lie, not a reserve.
  if (count < 0 || static_cast<std::size_t>(count) > remaining() / 4) {
    return Fail("a string list of " + std::to_string(count) + " entries in " +
                std::to_string(remaining()) + " bytes");
  }
  values->clear();
  values->reserve(static_cast<std::size_t>(count));
  std::string item;
  for (std::int32_t k = 0; k < count; ++k) {
    if (!String(&item)) return false;
    values->push_back(std::move(item));
  }
  return true;
}

bool Reader::Skip(std::size_t bytes) {
  if (!Need(bytes, "more bytes")) return false;
  position_ += bytes;
  return true;
}

bool Reader::SkipValue(int type) {
  // Compounds nest; the depth bound keeps a hostile answer from recursing without end.
  struct Skipper {
    Reader& in;
    bool Value(int t, int depth) {
      std::string text;
      std::int32_t n = 0;
      int count = 0;
      switch (t) {
        case kTypeUbyte:
        case kTypeByte:
          return in.Skip(1);
        case kTypeInteger:
        case kTypeColor:
          return in.Skip(4);
        case kTypeDouble:
          return in.Skip(8);
        case kTypePositionLonLat:
        case kTypePosition2d:
          return in.Skip(16);
        case kTypePositionLonLatAlt:
        case kTypePosition3d:
          return in.Skip(24);
        case kTypeBoundingBox:
          return in.Skip(32);
        case kTypePositionRoadmap:
          return in.String(&text) && in.Skip(9);
        case kTypeString:
          return in.String(&text);
        case kTypeStringList: {
          std::vector<std::string> list;
          return in.StringList(&list);
        }
        case kTypeDoubleList:
          if (!in.Int(&n)) return false;
          if (n < 0 || static_cast<std::size_t>(n) > in.remaining() / 8) {
            return in.Fail("a double list of " + std::to_string(n) + " entries");
          }
          return in.Skip(8 * static_cast<std::size_t>(n));
        case kTypePolygon:
          if (!in.Ubyte(&count)) return false;
          if (count == 0 && !in.Int(&n)) return false;
          if (count != 0) n = count;
          if (n < 0 || static_cast<std::size_t>(n) > in.remaining() / 16) {
            return in.Fail("a polygon of " + std::to_string(n) + " points");
          }
          return in.Skip(16 * static_cast<std::size_t>(n));
        case kTypeCompound:
          if (depth >= kMaxCompoundDepth) return in.Fail("compound values nested too deep");
          if (!in.Int(&n)) return false;
          if (n < 0 || static_cast<std::size_t>(n) > in.remaining()) {
            return in.Fail("a compound of " + std::to_string(n) + " items");
          }
          for (std::int32_t k = 0; k < n; ++k) {
            int item_type = 0;
            if (!in.Ubyte(&item_type) || !Value(item_type, depth + 1)) return false;
          }
          return true;
        default:
          return in.Fail("an unknown value type " + Hex(t));
      }
    }
  };
  return Skipper{*this}.Value(type, 0);
}

bool ReadCommandHead(Reader& in, CommandHead* head) {
  const std::size_t start = in.position();
  int length = 0;
  if (!in.Ubyte(&length)) return false;
  std::size_t header = 2;
  std::size_t total = static_cast<std::size_t>(length);
  if (length == 0) {
    std::int32_t extended = 0;
    if (!in.Int(&extended)) return false;
    header = 6;
    if (extended < 0) return in.Fail("a command length of " + std::to_string(extended));
    total = static_cast<std::size_t>(extended);
  }
  if (total < header) {
    return in.Fail("a command length of " + std::to_string(total) + " (its header alone takes " +
                   std::to_string(header) + ")");
  }
  const std::size_t consumed = in.position() - start;
  if (total - consumed > in.remaining()) {
    return in.Fail("a command of " + std::to_string(total) + " bytes with " +
                   std::to_string(in.remaining() + consumed) + " left in the answer");
  }
  if (!in.Ubyte(&head->id)) return false;
  head->end = start + total;
  return true;
}

bool FinishCommand(Reader& in, const CommandHead& head) {
  if (!in.ok()) return false;
  if (in.position() > head.end) {
    return in.Fail("command " + Hex(head.id) + " read past its length");
  }
  return in.Skip(head.end - in.position());
}

bool ReadStatus(Reader& in, int command, StatusAnswer* status) {
  CommandHead head;
  if (!ReadCommandHead(in, &head)) return false;
  if (head.id != command) {
    return in.Fail("a status answer to command " + Hex(command) + ", found command " +
                   Hex(head.id));
  }
  status->command = head.id;
  if (!in.Ubyte(&status->result) || !in.String(&status->description)) return false;
  if (status->result != kResultOk && status->result != kResultError &&
      status->result != kResultNotImplemented) {
    return in.Fail("a result type 0x00, 0x01 or 0xff, found " + Hex(status->result));
  }
  if (in.position() != head.end) return in.Fail("a status answer of its announced length");
  return true;
}

bool ReadVersion(Reader& in, VersionAnswer* version) {
  StatusAnswer status;
  if (!ReadStatus(in, 0x00, &status)) return false;
  if (status.result != kResultOk) return in.Fail("getVersion refused: " + status.description);
  CommandHead head;
  if (!ReadCommandHead(in, &head)) return false;
  if (head.id != 0x00) return in.Fail("getVersion's answer, found command " + Hex(head.id));
  std::int32_t api = 0;
  if (!in.Int(&api) || !in.String(&version->version)) return false;
  if (in.position() != head.end) return in.Fail("getVersion's answer of its announced length");
  version->api_version = api;
  return true;
}

}  // namespace mergemu::sumo::detail::traci
