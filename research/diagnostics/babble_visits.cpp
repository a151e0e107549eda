// How often goal babbling visits each band of distance to a joint limit, against where the offline
// test's tasks start. Usage:
//
//   babble_visits CONFIG ITERATIONS [SEED]
//
// Runs ITERATIONS learning iterations of the trial configuration CONFIG (JSON, as for `xcsf-arm
// trial --config`; its learner learning as usual) and counts, per joint and over all joints, the
// postures goal babbling visits by band of min(x, 1 - x), x the joint's normalised angle (0 at a
// limit, 0.5 at the centre); the same for the start postures of the trial's test tasks. Prints one
// Markdown table: band, then per column the share of visits (all joints pooled, then q1, q2, ...)
// and the test starts' share.
#include <algorithm>
#include <cstdint>
#include <iomanip>
#include <iostream>
#include <string>
#include <vector>

#include "common.hpp"
#include "engine/trial.hpp"
#include "engine/trial_config.hpp"

using namespace xcsfarm;

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: babble_visits CONFIG ITERATIONS [SEED]\n";
    return 2;
  }
  nlohmann::json j = diagnostics::read_json(argv[1]);
  const std::int64_t iterations = std::stoll(argv[2]);
  j["iterations"] = iterations;
  j["test"]["interval"] = iterations;
  if (argc > 3) j["seed"] = std::stoull(argv[3]);
  const engine::TrialConfig config = engine::trial_config_from_json(j);
  engine::Trial trial(config);
  const arm::ArmModel& model = trial.model();
  const int n = model.dof();
  const std::vector<double> edges{0.0, 0.05, 0.10, 0.15, 0.20, 0.30, 0.40, 0.5000001};
  const std::size_t bands = edges.size() - 1;
  const auto band = [&](double x) {
    const double d = std::min(x, 1.0 - x);
    std::size_t b = 0;
    while (b + 1 < bands && d >= edges[b + 1]) ++b;
    return b;
  };
  // visits[joint][band], joint n is the nearest limit over all joints.
  std::vector<std::vector<double>> visits(n + 1, std::vector<double>(bands, 0.0));
  std::vector<std::vector<double>> starts(n + 1, std::vector<double>(bands, 0.0));
  const auto count = [&](std::vector<std::vector<double>>& into, const arm::JointVector& q) {
    const arm::JointVector x = model.normalise(q);
    double nearest = 0.5;
    for (int i = 0; i < n; ++i) {
      into[i][band(x[i])] += 1;
      nearest = std::min(nearest, std::min(x[i], 1.0 - x[i]));
    }
    into[n][band(nearest)] += 1;
  };
  for (std::int64_t k = 0; k < iterations; ++k) {
    trial.learn(1);
    count(visits, trial.posture());
  }
  for (const engine::ReachingTask& task : trial.test_tasks()) count(starts, task.start);
  std::cout << "| distance to the limit | babbling, nearest joint | test starts, nearest joint |";
  for (int i = 0; i < n; ++i) std::cout << " babbling q" << i + 1 << " |";
  std::cout << " test starts, per joint |\n|";
  for (int c = 0; c < n + 3; ++c) std::cout << " --- |";
  std::cout << "\n" << std::fixed << std::setprecision(3);
  for (std::size_t b = 0; b < bands; ++b) {
    const auto share = [&](const std::vector<std::vector<double>>& v, int i) {
      double total = 0.0;
      for (const double c : v[i]) total += c;
      return total > 0 ? v[i][b] / total : 0.0;
    };
    double start_per_joint = 0.0;
    for (int i = 0; i < n; ++i) start_per_joint += share(starts, i) / n;
    std::cout << "| " << std::setprecision(2) << edges[b] << "-" << std::min(0.5, edges[b + 1])
              << std::setprecision(3) << " | " << share(visits, n) << " | " << share(starts, n)
              << " |";
    for (int i = 0; i < n; ++i) std::cout << " " << share(visits, i) << " |";
    std::cout << " " << start_per_joint << " |\n";
  }
  return 0;
}
