#pragma once
// FNV-1a, 64 bit (Fowler, Noll, Vo): the checksum of saved learners and the population hash of the
// tests. Not cryptographic; it detects truncation and accidental corruption.

#include <cstdint>
#include <string_view>

namespace xcsfarm {

inline constexpr std::uint64_t kFnvOffsetBasis = 14695981039346656037ULL;
inline constexpr std::uint64_t kFnvPrime = 1099511628211ULL;

constexpr std::uint64_t fnv1a64(std::string_view bytes, std::uint64_t hash = kFnvOffsetBasis) {
  for (const char c : bytes) {
    hash ^= static_cast<std::uint8_t>(c);
    hash *= kFnvPrime;
  }
  return hash;
}

}  // namespace xcsfarm
