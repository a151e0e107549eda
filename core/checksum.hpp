#pragma once
// FNV-1a, 64 bit (Fowler, Noll, Vo): the checksum of saved learners and results files and the
// population hash of the tests. Bob Jenkins' lookup3 (hashlittle): the checksum HDF5 stores in its
// metadata (engine/hdf5.cpp recomputes one). Neither is cryptographic; they detect truncation and
// accidental corruption.

#include <cstddef>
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

namespace detail {
constexpr std::uint32_t rotl(std::uint32_t x, int k) {
  return (x << k) | (x >> (32 - k));
}
constexpr std::uint32_t byte_at(std::string_view bytes, std::size_t i) {
  return static_cast<std::uint8_t>(bytes[i]);
}
}  // namespace detail

// lookup3's hashlittle over `bytes`, taken a byte at a time (the result does not depend on the
// machine's byte order).
constexpr std::uint32_t lookup3(std::string_view bytes, std::uint32_t initval = 0) {
  using detail::byte_at;
  using detail::rotl;
  std::uint32_t a = 0xdeadbeefU + static_cast<std::uint32_t>(bytes.size()) + initval;
  std::uint32_t b = a, c = a;
  std::size_t at = 0, left = bytes.size();
  const auto word = [&](std::size_t i, std::size_t n) {
    std::uint32_t w = 0;
    for (std::size_t k = 0; k < n && k < 4; ++k) w += byte_at(bytes, i + k) << (8 * k);
    return w;
  };
  while (left > 12) {
    a += word(at, 4);
    b += word(at + 4, 4);
    c += word(at + 8, 4);
    a -= c, a ^= rotl(c, 4), c += b;
    b -= a, b ^= rotl(a, 6), a += c;
    c -= b, c ^= rotl(b, 8), b += a;
    a -= c, a ^= rotl(c, 16), c += b;
    b -= a, b ^= rotl(a, 19), a += c;
    c -= b, c ^= rotl(b, 4), b += a;
    at += 12;
    left -= 12;
  }
  if (left == 0) return c;
  a += word(at, left);
  if (left > 4) b += word(at + 4, left - 4);
  if (left > 8) c += word(at + 8, left - 8);
  c ^= b, c -= rotl(b, 14);
  a ^= c, a -= rotl(c, 11);
  b ^= a, b -= rotl(a, 25);
  c ^= b, c -= rotl(b, 16);
  a ^= c, a -= rotl(c, 4);
  b ^= a, b -= rotl(a, 14);
  c ^= b, c -= rotl(b, 24);
  return c;
}

}  // namespace xcsfarm
