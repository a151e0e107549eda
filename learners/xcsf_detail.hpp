#pragma once
// What the parts of the XCSF implementation share (learners/xcsf.cpp, xcsf_evolution.cpp,
// xcsf_export.cpp): the uniform draws every random decision uses and the constants of the
// authors' Java XCSF. Internal to learners/.

#include <cmath>
#include <numbers>

#include "core/random.hpp"
#include "learners/xcsf.hpp"

namespace xcsfarm::learners::detail {

// Uniform in [0, 1) from the top 53 bits of one draw: fixed by the engine alone, independent of
// the standard library's distributions.
inline double uniform(Rng& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}
inline double uniform(Rng& rng, double lo, double hi) {
  return lo + (hi - lo) * uniform(rng);
}

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kCoverFitness = 0.01;     // docs/DESIGN.md section 4
constexpr double kOffspringFitness = 0.1;  // offspring fitness = 0.1 * parent fitness per micro
constexpr double kMaxAngleStep = std::numbers::pi / 4.0;

// Younger than 1 / beta updates (the young-field gate).
inline bool young(const XcsfFieldStats& s, double beta) {
  return static_cast<double>(s.experience) * beta < 1.0;
}

inline double wrap_angle(double a) {
  a = std::fmod(a, kTwoPi);
  return a < 0.0 ? a + kTwoPi : a;
}

}  // namespace xcsfarm::learners::detail
