#pragma once
// The random engine every component takes by reference (randomness is passed in, never
// global). std::mt19937_64's output sequence is fixed by the C++ standard, so a seed gives
// the same stream on every platform; the distributions (std::normal_distribution and friends) are
// the standard library's, so bit-identical results are promised for one toolchain (Debian 12's
// libstdc++), not across standard libraries.

#include <cstdint>
#include <random>

namespace xcsfarm {

using Rng = std::mt19937_64;

}  // namespace xcsfarm
