// The single movement (paper Figs. 9 and 10) on a stored population, step by step: what the
// learnt model asks of each joint and what that does to the hand, against the arm's exact
// Jacobian at the same posture. Usage:
//
//   movement_anatomy TRIAL_FILE.h5 [STEPS.csv|- [CHANGES.json]]
//
// TRIAL_FILE is a finished trial with `movement.enabled` (trials/<experiment>/trial-NNN.h5 of
// configs/paper/fig9_10.json). The movement is replayed exactly as the trial ran it (the same
// trace; CHANGES.json, a JSON object such as {"null_space_gain": 0.01}, is merged onto the stored
// configuration first, as `xcsf-arm retest --test` does). At each step t, at the posture q_t:
//   models     the number of local models the controller uses there;
//   jac_err    ||J - J_true||_F / ||J_true||_F of their activity-weighted mean Jacobian;
//   the command split into its task part (the same controller with the secondary gain 0) and its
//   null-space part (the rest), both for the learnt models and for J_true alone (the oracle at
//   this posture), in rad per step; the hand motion the learnt null-space part causes by the true
//   kinematics, ||J_true q_dot_null|| (zero for the oracle: the null space it uses is the arm's),
//   in task units; and the velocity limit: the controller's command is scaled by one factor so
//   that no joint exceeds its limit (arm/motor.hpp), so per step the joint that sets the factor
//   (the largest |command_j| / limit_j, "limiting") and the factor itself.
// Prints a summary (one block, then the same as one line `json {...}`), and writes every step to
// STEPS.csv when given.
#include <cmath>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "arm/controller.hpp"
#include "arm/task_space.hpp"
#include "common.hpp"
#include "engine/retest.hpp"
#include "engine/trial.hpp"
#include "engine/trial_config.hpp"

using namespace xcsfarm;
using diagnostics::median;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: movement_anatomy TRIAL_FILE.h5 [STEPS.csv [CHANGES.json]]\n";
    return 2;
  }
  const engine::RetestSource source = engine::read_retest_source(argv[1]);
  if (source.format != "xcsf-arm trial" || source.experiments.size() != 1) {
    std::cerr << "movement_anatomy: " << argv[1] << " is not a trial file\n";
    return 2;
  }
  const engine::RetestSource::StoredExperiment& e = source.experiments.front();
  const engine::RetestSource::StoredTrial* stored = nullptr;
  for (const auto& t : e.trials) {
    if (t) stored = &*t;
  }
  nlohmann::json stored_config = engine::with_stored_defaults(e.config);
  if (argc > 3) stored_config.merge_patch(diagnostics::read_json(argv[3]));
  engine::TrialConfig config = engine::trial_config_from_json(stored_config);
  config.seed = stored->seed;
  if (!config.movement.enabled) {
    std::cerr << "movement_anatomy: the trial has no movement (movement.enabled is false)\n";
    return 2;
  }
  const auto trial = engine::Trial::at_end(config, stored->population, argv[1]);
  const engine::MovementTrace trace = trial->movement();
  const arm::ArmModel& model = trial->model();
  const arm::TaskSpace space = config.task_space;
  const int n = model.dof();
  const engine::MovementOptions& m = config.movement;
  const arm::Controller controller(model, config.controller);
  arm::SecondaryTask centre = arm::SecondaryTask::centre(model, config.null_space_gain);
  arm::SecondaryTask preferred = centre;
  preferred.prefer(model, m.joint, m.angle, "/movement/joint");
  arm::SecondaryTask none = centre;
  none.gain = 0.0;
  const Eigen::Vector3d goal = arm::to_task(model, space, m.goal);
  const arm::JointVector& vmax = model.max_velocity();

  const auto ws = trial->learner().make_workspace();
  LocalModelSet models(3, n), exact(3, n);
  std::ofstream csv;
  if (argc > 2 && std::string(argv[2]) != "-") {
    csv.open(argv[2]);
    csv << "t,distance,models,jac_err,task_norm,null_norm,null_hand,oracle_task_norm,"
           "oracle_null_norm,limiting,scale";
    for (int j = 0; j < n; ++j) csv << ",q" << j + 1 << ",cmd" << j + 1;
    csv << "\n";
  }
  std::vector<double> err_before, err_after, null_hand_before, null_hand_after, align_before,
      scale_before, scale_after;
  std::vector<int> limiting_before(n, 0), limiting_after(n, 0);
  int steps_before = 0, steps_after = 0;
  for (int t = 0; t < m.steps; ++t) {
    const arm::JointVector q = trace.q.row(t).transpose();
    Eigen::Vector3d xi;
    arm::Jacobian truth;
    arm::task_kinematics(model, space, q, xi, &truth);
    const Eigen::Vector3d want = arm::task_difference(space, goal, xi);
    const arm::SecondaryTask& task = t < m.switch_at ? centre : preferred;
    trial->learner().look_at(q, *ws);
    trial->learner().models(*ws, models);
    Eigen::MatrixXd mean = Eigen::MatrixXd::Zero(3, n);
    double activity = 0.0;
    for (int k = 0; k < models.size(); ++k) {
      mean += models.activity(k) * models.jacobian(k);
      activity += models.activity(k);
    }
    const double err =
        activity > 0 ? (mean / activity - truth).norm() / truth.norm() : std::nan("");
    const arm::JointVector full = controller.command(models, want, q, task);
    const arm::JointVector task_part = controller.command(models, want, q, none);
    const arm::JointVector null_part = full - task_part;
    exact.clear();
    exact.add(1.0, truth);
    const arm::JointVector oracle_full = controller.command(exact, want, q, task);
    const arm::JointVector oracle_task = controller.command(exact, want, q, none);
    const double null_hand = (truth * null_part).norm();
    int limiting = 0;
    for (int j = 1; j < n; ++j) {
      if (std::abs(full[j]) / vmax[j] > std::abs(full[limiting]) / vmax[limiting]) limiting = j;
    }
    const double scale = std::min(1.0, vmax[limiting] / std::abs(full[limiting]));
    if (scale < 1.0) ++(t < m.switch_at ? limiting_before : limiting_after)[limiting];
    (t < m.switch_at ? scale_before : scale_after).push_back(scale);
    const bool reaching = trace.reached_at < 0 || t < trace.reached_at;
    if (t < m.switch_at) {
      err_before.push_back(err);
      null_hand_before.push_back(null_hand);
      ++steps_before;
      if (reaching && want.norm() > 0) {
        // How well the hand's motion by the true kinematics points at the goal (1: straight).
        const Eigen::Vector3d moved = truth * task_part;
        if (moved.norm() > 0)
          align_before.push_back(moved.dot(want) / (moved.norm() * want.norm()));
      }
    } else {
      err_after.push_back(err);
      null_hand_after.push_back(null_hand);
      ++steps_after;
    }
    if (t == m.switch_at) {
      std::cout << "at t = " << t << " (the switch): null-space command learnt |"
                << null_part.norm() << "| rad/step, oracle |" << (oracle_full - oracle_task).norm()
                << "|; the learnt null-space command moves the hand by " << null_hand
                << " task units per step (oracle 0); distance to the goal " << trace.distance[t]
                << " m\n  learnt null-space command per joint:";
      for (int j = 0; j < n; ++j) std::cout << " " << null_part[j];
      std::cout << "\n  oracle null-space command per joint:";
      for (int j = 0; j < n; ++j) std::cout << " " << oracle_full[j] - oracle_task[j];
      std::cout << "\n";
    }
    if (csv) {
      csv << t << "," << trace.distance[t] << "," << models.size() << "," << err << ","
          << task_part.norm() << "," << null_part.norm() << "," << null_hand << ","
          << oracle_task.norm() << "," << (oracle_full - oracle_task).norm() << ","
          << (scale < 1.0 ? limiting + 1 : 0) << "," << scale;
      for (int j = 0; j < n; ++j) csv << "," << q[j] << "," << full[j];
      csv << "\n";
    }
  }
  double after_max = 0.0;
  for (int t = m.switch_at + 20; t < m.steps; ++t)
    after_max = std::max(after_max, trace.distance[t]);
  std::cout << "reached at step " << trace.reached_at << " (stored trace: the same replay); "
            << "largest distance after t = " << m.switch_at + 20 << ": " << after_max << " m\n";
  std::cout << "model error along the path, median: before the switch " << median(err_before)
            << ", after " << median(err_after) << "\n";
  std::cout << "direction of the task motion to the goal (cosine, true kinematics), median while "
               "reaching: "
            << median(align_before) << "\n";
  std::cout << "hand motion from the learnt null-space command, median before / after the switch: "
            << median(null_hand_before) << " / " << median(null_hand_after)
            << " task units per step\n";
  double plateau = 0.0;
  for (int t = std::max(0, m.switch_at - 100); t < m.switch_at; ++t) plateau += trace.distance[t];
  std::cout << "mean distance over the 100 steps before the switch: "
            << plateau / std::min(100, m.switch_at) << " m\n";
  std::cout << "steps whose command joint j limits, before / after the switch:";
  for (int j = 0; j < n; ++j) {
    std::cout << " q" << j + 1 << " " << limiting_before[j] << "/" << limiting_after[j];
  }
  std::cout << " (of " << steps_before << "/" << steps_after << "); velocity-limit factor, median "
            << median(scale_before) << " / " << median(scale_after) << "\n";
  // The same figures as one JSON line, for research/diagnostics/movement_summary.py.
  nlohmann::json line = {{"reached_at", trace.reached_at},
                         {"largest_after", after_max},
                         {"plateau", plateau / std::min(100, m.switch_at)},
                         {"error_before", median(err_before)},
                         {"error_after", median(err_after)},
                         {"cosine", median(align_before)},
                         {"leak_before", median(null_hand_before)},
                         {"leak_after", median(null_hand_after)},
                         {"limiting_before", limiting_before},
                         {"limiting_after", limiting_after}};
  std::cout << "json " << line.dump() << "\n";
  return 0;
}
