#pragma once
// What the engine needs of a learner of velocity kinematics, in the arm's own units (docs/DESIGN.md
// section 2): the trial, the offline test, the single movement, checkpoints and results files use
// only this interface and never ask which learner they hold.
//
// The learner is the learnt model; a LearnerWorkspace, made by the learner and owned by the caller
// (one per run and thread, as Pinocchio's Data beside its Model), holds what one control or
// learning step at a posture needs: for XCSF the match set at the posture and the tracker that
// matches incrementally along a path. One step at posture q:
//
//   learner.look_at(q, ws);                       // e.g. match the receptive fields at q
//   learner.models(ws, out);                      // the controller's view at q
//   xi_dot = learner.predict(ws, q_dot);          // the predicted motion (the learning curve)
//   learner.learn(ws, q_dot, xi_dot, rng);        // learning: the sample at q; ends the look
//
// look_at, models and predict never change the learner, so many threads may test one learner,
// each with its own workspace.
//
// While the learner does not change (a test, the single movement), what depends on its models
// alone is a constant of the whole run: constant_models() hands out the models once, and a set
// that uses the table (LocalModelSet::use_table) receives them by reference from models(), the
// same models with the same activities, in the same order, as the copies it receives otherwise.
//
// Two learners are built in: XCSF (learners/xcsf.hpp, adapted to the arm's units here) and the
// oracle (the arm's analytic Jacobian as one local model of weight 1, its columns scaled by the
// motors' gains; the stale oracle keeps the body it was made for). make_learner() is the one
// place that knows them.

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "arm/arm_model.hpp"
#include "arm/task_space.hpp"
#include "core/check.hpp"
#include "core/local_models.hpp"
#include "core/random.hpp"
#include "core/receptive_fields.hpp"
#include "engine/trial_config.hpp"

namespace xcsfarm::engine {

// A learner's per-run data. Each learner's workspace type names its kind (a tag address), so that
// a learner given another learner's workspace fails a check instead of misreading it.
class LearnerWorkspace {
 public:
  virtual ~LearnerWorkspace() = default;
  const void* kind() const { return kind_; }

 protected:
  explicit LearnerWorkspace(const void* kind) : kind_(kind) {}

 private:
  const void* kind_;
};

// `ws` as the workspace type W (with `static constexpr const void* kKind`).
template <typename W>
W& workspace_as(LearnerWorkspace& ws) {
  XCSFARM_CHECK(ws.kind() == W::kKind, "a learner was given another learner's workspace");
  return static_cast<W&>(ws);
}
template <typename W>
const W& workspace_as(const LearnerWorkspace& ws) {
  XCSFARM_CHECK(ws.kind() == W::kKind, "a learner was given another learner's workspace");
  return static_cast<const W&>(ws);
}

struct LearnerStatistics {
  int macro = 0;           // receptive fields (macro-classifiers); 1 for the oracle
  std::int64_t micro = 0;  // numerosity sum; 1 for the oracle
};

class KinematicsLearner {
 public:
  virtual ~KinematicsLearner() = default;

  // A workspace for this learner (and any learner of its kind, e.g. one restored from it).
  virtual std::unique_ptr<LearnerWorkspace> make_workspace() const = 0;

  // Looks at posture `q` (rad, dof entries): what models() and predict() answer until the next
  // look_at() or learn(). Along a path of nearby postures a learner may reuse work from the
  // previous look (XCSF matches incrementally); the answers are the same bit for bit.
  virtual void look_at(const arm::JointVector& q, LearnerWorkspace& ws) const = 0;
  // The local models active at the posture looked at: Jacobians 3 x dof, task units per rad.
  // Replaces the contents of `out`; refers to the models of out.table() where that table is this
  // learner's (constant_models()) and still valid, and copies them otherwise.
  virtual void models(const LearnerWorkspace& ws, LocalModelSet& out) const = 0;
  // Every model models() can give while the learner stays as it is, once, keyed (3 x dof): valid
  // until the learner next changes (learn(), body_changed()), after which models() ignores it.
  // Null where no model is constant (the oracle's moves with the posture).
  virtual std::shared_ptr<const ModelTable> constant_models() const { return nullptr; }
  // The predicted task-space motion (3 entries, task units per step) of joint motion `q_dot` at
  // the posture looked at (the executed motion or the command, as the trial's learn_from says).
  virtual Eigen::Vector3d predict(const LearnerWorkspace& ws,
                                  const arm::JointVector& q_dot) const = 0;
  // Learns from the sample (the posture looked at, q_dot as predict() takes it, xi_dot observed)
  // and ends the look. Returns whether it triggered learning (XCSF learns only from failures).
  virtual bool learn(LearnerWorkspace& ws, const arm::JointVector& q_dot,
                     const Eigen::Vector3d& xi_dot, Rng& rng) = 0;

  // The trial's body changed (an event, engine/trial_config.hpp): `body` is the arm from now on,
  // valid while the trial lives. A learner that learns keeps its own view of the body it
  // started on (its input normalisation included) and ignores this, as does the stale oracle;
  // the oracle follows it.
  virtual void body_changed(const arm::ArmModel& body) { (void)body; }

  virtual LearnerStatistics statistics() const = 0;
  // Counters of this learner's own for reports (the `trial` command's output): XCSF gives
  // {"evolution": {...}, "condensing": bool}; empty by default.
  virtual nlohmann::json report() const { return nlohmann::json::object(); }
  // The learnt receptive fields (core/receptive_fields.hpp); empty for a learner without fields.
  virtual ReceptiveFields receptive_fields() const { return {}; }
  // An exact image of the learnt model, restored by make_learner(); empty when there is nothing
  // to keep (the oracle).
  virtual std::string save() const = 0;
};

// The learner `config` asks for on `model`, new or (with `image`, from save()) restored; `source`
// names the image in messages. Throws InputError for an image that is corrupt or of another
// learner.
std::unique_ptr<KinematicsLearner> make_learner(const arm::ArmModel& model,
                                                const TrialConfig& config,
                                                const std::string* image = nullptr,
                                                const std::string& source = "checkpoint");

// The final learner of a trial of `config` rebuilt from the population it left (its
// receptive_fields(), as its trial file stores them), for testing: look_at(), models() and
// predict() answer as that learner did (`xcsf-arm retest`). The oracle has an empty population.
// Throws InputError naming `source` for a population of another learner, arm or configuration.
std::unique_ptr<KinematicsLearner> learner_from_population(const arm::ArmModel& model,
                                                           const TrialConfig& config,
                                                           const ReceptiveFields& population,
                                                           const std::string& source);

// About the bytes that make_learner()'s new learner on `model`, a workspace for it and the
// trial's local models (room for max_population + 4, also for the oracle) take at most, and the
// bytes of its receptive fields as a trial records them (receptive_fields() with the extents; 0
// for the oracle): estimate_trial_memory's shares of the learner. In double, as
// Xcsf::storage_bytes.
double learner_storage_bytes(const arm::ArmModel& model, const TrialConfig& config);
double receptive_field_bytes(const arm::ArmModel& model, const TrialConfig& config);

// u, the scale from the arm's task units to the units XCSF sees, for the trial's task space and
// learner length unit: lengths scaled, angles not.
Eigen::Vector3d learner_output_scale(const TrialConfig& config);

}  // namespace xcsfarm::engine
