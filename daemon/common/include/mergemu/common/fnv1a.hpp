// FNV-1a, 64 bits (Fowler, Noll, Vo): the project's one content hash, for the weights file's
// content_hash, the run's config hash and the bootstrap streams. Small and dependency-free; it
// detects accidental corruption and edits, not tampering.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace mergemu::common {

// h = 0xcbf29ce484222325; for each byte b: h = (h xor b) * 0x100000001b3 (mod 2^64).
[[nodiscard]] std::uint64_t Fnv1a64(std::string_view bytes);

// "fnv1a64:" + 16 lowercase hex digits.
[[nodiscard]] std::string Fnv1a64Text(std::uint64_t hash);
[[nodiscard]] inline std::string Fnv1a64Text(std::string_view bytes) {
  return Fnv1a64Text(Fnv1a64(bytes));
}

}  // namespace mergemu::common
