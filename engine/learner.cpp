#include "engine/learner.hpp"

#include <atomic>
#include <utility>

#include "arm/controller.hpp"
#include "learners/xcsf.hpp"

namespace xcsfarm::engine {
namespace {

// ---- The oracle: the arm's true Jacobian in the trial's task space --------------------------

class OracleWorkspace : public LearnerWorkspace {
 public:
  static constexpr char kTag = 0;
  static constexpr const void* kKind = &kTag;
  OracleWorkspace() : LearnerWorkspace(kKind) {}
  arm::Jacobian jacobian;  // of the joint motion (what predict() maps)
  arm::Jacobian command;   // of the command: the columns scaled by the motors' gains
};

class OracleLearner : public KinematicsLearner {
 public:
  // `follows`: the oracle of the changed body (true) or the stale one (false); `of_command`:
  // predict() maps the command (learn_from = command) rather than the executed motion.
  OracleLearner(const arm::ArmModel& model, arm::TaskSpace space, bool follows, bool of_command)
      : model_(&model), space_(space), follows_(follows), of_command_(of_command) {}

  std::unique_ptr<LearnerWorkspace> make_workspace() const override {
    return std::make_unique<OracleWorkspace>();
  }
  void look_at(const arm::JointVector& q, LearnerWorkspace& ws) const override {
    Eigen::Vector3d xi;
    OracleWorkspace& w = workspace_as<OracleWorkspace>(ws);
    arm::task_kinematics(*model_, space_, q, xi, &w.jacobian);
    // What a command does: a changed motor scales its column, a locked joint zeroes it.
    if (model_->has_motor_change()) w.command = w.jacobian * model_->motor_gain().asDiagonal();
  }
  void models(const LearnerWorkspace& ws, LocalModelSet& out) const override {
    const OracleWorkspace& w = workspace_as<OracleWorkspace>(ws);
    out.reset(3, model_->dof());
    out.add(1.0, model_->has_motor_change() ? w.command : w.jacobian);
  }
  Eigen::Vector3d predict(const LearnerWorkspace& ws,
                          const arm::JointVector& q_dot) const override {
    const OracleWorkspace& w = workspace_as<OracleWorkspace>(ws);
    return (of_command_ && model_->has_motor_change() ? w.command : w.jacobian) * q_dot;
  }
  bool learn(LearnerWorkspace&, const arm::JointVector&, const Eigen::Vector3d&, Rng&) override {
    return false;
  }
  void body_changed(const arm::ArmModel& body) override {
    if (follows_) model_ = &body;
  }
  LearnerStatistics statistics() const override { return {1, 1}; }
  std::string save() const override { return {}; }

 private:
  const arm::ArmModel* model_;
  arm::TaskSpace space_;
  bool follows_;
  bool of_command_;
};

// ---- XCSF on the arm (paper section 3.2) ----------------------------------------------------
//
// The condition input is the posture normalised to [0, 1]^n by the joint ranges, the prediction
// input the joint motion (executed, or the command: TrialConfig::learn_from) divided by each
// joint's velocity limit (so that it is of order 1, docs/DESIGN.md section 4), the output the
// observed task-space motion times u (learner_output_scale). The learnt weights W (3 x n) map the
// scaled input, so the Jacobian in task units per rad is J = diag(1 / u) W diag(1 / v_max).

class XcsfArmWorkspace : public LearnerWorkspace {
 public:
  static constexpr char kTag = 0;
  static constexpr const void* kKind = &kTag;
  explicit XcsfArmWorkspace(const learners::Xcsf& xcsf) : LearnerWorkspace(kKind), data(xcsf) {}
  learners::XcsfWorkspace data;
};

// A state number no learner has had before: a model table names the state it was made of.
std::uint64_t next_state() {
  static std::atomic<std::uint64_t> counter{0};
  return counter.fetch_add(1, std::memory_order_relaxed) + 1;
}

learners::XcsfDims arm_dims(const arm::ArmModel& model) {
  learners::XcsfDims dims;
  dims.condition_dim = model.dof();
  dims.prediction_dim = model.dof();
  dims.output_dim = 3;
  dims.prediction_input = learners::PredictionInput::kSeparate;
  return dims;
}

class XcsfLearner : public KinematicsLearner {
 public:
  XcsfLearner(const arm::ArmModel& model, learners::Xcsf xcsf, const Eigen::Vector3d& output_scale)
      : model_(model),
        xcsf_(std::move(xcsf)),
        output_scale_(output_scale),
        row_scale_(output_scale.cwiseInverse()),
        column_scale_(model.max_velocity().cwiseInverse()) {}

  std::unique_ptr<LearnerWorkspace> make_workspace() const override {
    return std::make_unique<XcsfArmWorkspace>(xcsf_);
  }
  void look_at(const arm::JointVector& q, LearnerWorkspace& ws) const override {
    xcsf_.match(model_.normalise(q), workspace_as<XcsfArmWorkspace>(ws).data);
  }
  void models(const LearnerWorkspace& ws, LocalModelSet& out) const override {
    out.reset(3, model_.dof());
    const learners::XcsfWorkspace& w = workspace_as<XcsfArmWorkspace>(ws).data;
    const ModelTable* table = out.table();
    if (table != nullptr && table->owner() == this && table->version() == state_) {
      xcsf_.local_model_keys(w, out);
      return;
    }
    xcsf_.local_models(w, out, row_scale_.data(), column_scale_.data());
  }
  std::shared_ptr<const ModelTable> constant_models() const override {
    // Every field, in arm units, as models() would copy it.
    const int fields = xcsf_.macro_size();
    auto table = std::make_shared<ModelTable>(3, model_.dof(), fields, this, state_);
    for (int i = 0; i < fields; ++i) {
      xcsf_.model_jacobian(i, row_scale_.data(), column_scale_.data(), table->jacobian_data(i));
    }
    return table;
  }
  Eigen::Vector3d predict(const LearnerWorkspace& ws,
                          const arm::JointVector& q_dot) const override {
    Eigen::Vector3d out;
    xcsf_.predict(workspace_as<XcsfArmWorkspace>(ws).data,
                  q_dot.cwiseQuotient(model_.max_velocity()), out);
    return out.cwiseQuotient(output_scale_);
  }
  bool learn(LearnerWorkspace& ws, const arm::JointVector& q_dot, const Eigen::Vector3d& xi_dot,
             Rng& rng) override {
    const Eigen::Vector3d y = xi_dot.cwiseProduct(output_scale_);
    state_ = next_state();  // every model table of the learner before is stale
    return xcsf_.learn(workspace_as<XcsfArmWorkspace>(ws).data,
                       q_dot.cwiseQuotient(model_.max_velocity()), y, rng);
  }
  LearnerStatistics statistics() const override { return {xcsf_.macro_size(), xcsf_.micro_size()}; }
  nlohmann::json report() const override {
    const learners::XcsfStatistics s = xcsf_.statistics();
    return {{"evolution", learners::evolution_json(s)}, {"condensing", s.condensing}};
  }
  ReceptiveFields receptive_fields() const override { return xcsf_.export_population(); }
  std::string save() const override { return xcsf_.save_to_string(); }

 private:
  const arm::ArmModel& model_;
  learners::Xcsf xcsf_;
  Eigen::Vector3d output_scale_;
  // From the learner's units to the arm's: J_arm = diag(row_scale_) J diag(column_scale_).
  Eigen::Vector3d row_scale_;           // 1 / output_scale_
  arm::JointVector column_scale_;       // 1 / max_velocity
  std::uint64_t state_ = next_state();  // changes with every learn()
};

}  // namespace

Eigen::Vector3d learner_output_scale(const TrialConfig& config) {
  const double u = length_unit_per_metre(config.learner_length_unit);
  if (config.task_space == arm::TaskSpace::kCartesian) return Eigen::Vector3d::Constant(u);
  return {u, 1.0, 1.0};  // d scaled; rho and psi are angles
}

double learner_storage_bytes(const arm::ArmModel& model, const TrialConfig& config) {
  // The trial's local models, reserved for max_population + 4 of them whatever the learner: an
  // activity and a Jacobian (3 x dof) each.
  const double models = (static_cast<double>(config.xcsf.max_population) + 4) *
                        (1 + 3.0 * model.dof()) * sizeof(double);
  if (config.learner != LearnerKind::kXcsf) return models;
  // An offline test's own workspace (one per thread it runs on; counted once) and its constants:
  // the model table (a Jacobian per field) and the controller's analysis of it.
  const double capacity = static_cast<double>(config.xcsf.max_population) + 4;
  const double constants = capacity * (3.0 * model.dof() * sizeof(double) +
                                       arm::Controller::prepared_bytes_per_model(model.dof()));
  return learners::Xcsf::storage_bytes(arm_dims(model), config.xcsf) +
         learners::Xcsf::workspace_bytes(arm_dims(model), config.xcsf) + constants + models;
}

double receptive_field_bytes(const arm::ArmModel& model, const TrialConfig& config) {
  if (config.learner != LearnerKind::kXcsf) return 0.0;
  const learners::XcsfDims dims = arm_dims(model);
  const double n = dims.condition_dim, m = dims.output_dim, p = dims.prediction_dim;
  // Per field: centres, stretches, angles, shapes, Jacobians, offsets, five scalars and the
  // extents.
  const double per_field = n + n + n * (n - 1) / 2 + n * n + m * p + m + 5 + n;
  return static_cast<double>(config.xcsf.max_population) * per_field * sizeof(double);
}

std::unique_ptr<KinematicsLearner> make_learner(const arm::ArmModel& model,
                                                const TrialConfig& config, const std::string* image,
                                                const std::string& source) {
  switch (config.learner) {
    case LearnerKind::kOracle:
    case LearnerKind::kStaleOracle:
      if (image != nullptr && !image->empty()) {
        throw InputError(source, "holds a learner, but the configuration asks for the oracle");
      }
      return std::make_unique<OracleLearner>(model, config.task_space,
                                             config.learner == LearnerKind::kOracle,
                                             config.learn_from == MotionSource::kCommand);
    case LearnerKind::kXcsf: {
      if (image == nullptr) {
        return std::make_unique<XcsfLearner>(
            model, learners::Xcsf(arm_dims(model), config.xcsf, config.iterations),
            learner_output_scale(config));
      }
      learners::Xcsf xcsf = learners::Xcsf::restore_from_string(*image, source);
      const learners::XcsfDims want = arm_dims(model), got = xcsf.dims();
      if (got.condition_dim != want.condition_dim || got.prediction_dim != want.prediction_dim ||
          got.output_dim != want.output_dim || got.prediction_input != want.prediction_input) {
        throw InputError(source, "holds a learner for another arm (" +
                                     std::to_string(got.condition_dim) + " joints, this arm has " +
                                     std::to_string(want.condition_dim) + ")");
      }
      return std::make_unique<XcsfLearner>(model, std::move(xcsf), learner_output_scale(config));
    }
  }
  XCSFARM_CHECK(false, "unknown learner kind");
  return nullptr;
}

std::unique_ptr<KinematicsLearner> learner_from_population(const arm::ArmModel& model,
                                                           const TrialConfig& config,
                                                           const ReceptiveFields& population,
                                                           const std::string& source) {
  switch (config.learner) {
    case LearnerKind::kOracle:
    case LearnerKind::kStaleOracle:
      if (population.count != 0) {
        throw InputError(source, "holds receptive fields, but the configuration is the oracle's");
      }
      return make_learner(model, config);
    case LearnerKind::kXcsf:
      return std::make_unique<XcsfLearner>(
          model,
          learners::Xcsf::from_population(arm_dims(model), config.xcsf, config.iterations,
                                          population, source),
          learner_output_scale(config));
  }
  XCSFARM_CHECK(false, "unknown learner kind");
  return nullptr;
}

}  // namespace xcsfarm::engine
