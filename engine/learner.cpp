#include "engine/learner.hpp"

namespace xcsfarm::engine {

void OracleLearner::local_models(const arm::JointVector& q, LocalModelSet& out) const {
  Eigen::Vector3d xi;
  arm::Jacobian jacobian;
  arm::task_kinematics(model_, space_, q, xi, &jacobian);
  out.reset(3, model_.dof());
  out.add(1.0, jacobian);
}

Eigen::Vector3d OracleLearner::predict(const arm::JointVector& q,
                                       const arm::JointVector& q_dot) const {
  Eigen::Vector3d xi;
  arm::Jacobian jacobian;
  arm::task_kinematics(model_, space_, q, xi, &jacobian);
  return jacobian * q_dot;
}

namespace {

learners::XcsfDims arm_dims(const arm::ArmModel& model) {
  learners::XcsfDims dims;
  dims.condition_dim = model.dof();
  dims.prediction_dim = model.dof();
  dims.output_dim = 3;
  dims.prediction_input = learners::PredictionInput::kSeparate;
  return dims;
}

}  // namespace

XcsfLearner::XcsfLearner(const arm::ArmModel& model, const learners::XcsfOptions& options,
                         std::int64_t total_iterations, const Eigen::Vector3d& output_scale)
    : model_(model),
      xcsf_(arm_dims(model), options, total_iterations),
      output_scale_(output_scale),
      row_scale_(output_scale.cwiseInverse()),
      column_scale_(model.max_velocity().cwiseInverse()) {}

XcsfLearner::XcsfLearner(const arm::ArmModel& model, learners::Xcsf xcsf,
                         const Eigen::Vector3d& output_scale)
    : model_(model),
      xcsf_(std::move(xcsf)),
      output_scale_(output_scale),
      row_scale_(output_scale.cwiseInverse()),
      column_scale_(model.max_velocity().cwiseInverse()) {}

void XcsfLearner::local_models(const arm::JointVector& q, LocalModelSet& out) const {
  out.reset(3, model_.dof());
  xcsf_.local_models(model_.normalise(q), out, row_scale_.data(), column_scale_.data());
}

namespace {
struct XcsfPathCache : KinematicsLearner::PathCache {
  learners::MatchTracker tracker;
};
}  // namespace

std::unique_ptr<KinematicsLearner::PathCache> XcsfLearner::make_path_cache() const {
  return std::make_unique<XcsfPathCache>();
}

void XcsfLearner::local_models_along_path(const arm::JointVector& q, LocalModelSet& out,
                                          PathCache* cache) const {
  auto* path = dynamic_cast<XcsfPathCache*>(cache);
  if (path == nullptr) return local_models(q, out);
  out.reset(3, model_.dof());
  xcsf_.local_models(model_.normalise(q), out, row_scale_.data(), column_scale_.data(),
                     path->tracker);
}

Eigen::Vector3d XcsfLearner::predict(const arm::JointVector& q,
                                     const arm::JointVector& q_dot) const {
  Eigen::Vector3d out;
  xcsf_.predict(model_.normalise(q), q_dot.cwiseQuotient(model_.max_velocity()), out);
  return out.cwiseQuotient(output_scale_);
}

bool XcsfLearner::learn(const arm::JointVector& q, const arm::JointVector& q_dot,
                        const Eigen::Vector3d& xi_dot, Rng& rng) {
  const Eigen::Vector3d y = xi_dot.cwiseProduct(output_scale_);
  return xcsf_.learn(model_.normalise(q), q_dot.cwiseQuotient(model_.max_velocity()), y, rng);
}

void XcsfLearner::begin_step(const arm::JointVector& q) {
  xcsf_.begin_step(model_.normalise(q));
}

void XcsfLearner::step_local_models(LocalModelSet& out) const {
  out.reset(3, model_.dof());
  xcsf_.step_local_models(out, row_scale_.data(), column_scale_.data());
}

Eigen::Vector3d XcsfLearner::step_predict(const arm::JointVector& q_dot) const {
  Eigen::Vector3d out;
  xcsf_.step_predict(q_dot.cwiseQuotient(model_.max_velocity()), out);
  return out.cwiseQuotient(output_scale_);
}

bool XcsfLearner::step_learn(const arm::JointVector& q_dot, const Eigen::Vector3d& xi_dot,
                             Rng& rng) {
  const Eigen::Vector3d y = xi_dot.cwiseProduct(output_scale_);
  return xcsf_.learn_step(q_dot.cwiseQuotient(model_.max_velocity()), y, rng);
}

LearnerStatistics XcsfLearner::statistics() const {
  return {xcsf_.macro_size(), xcsf_.micro_size()};
}

Eigen::Vector3d learner_output_scale(const TrialConfig& config) {
  const double u = length_unit_per_metre(config.learner_length_unit);
  if (config.task_space == arm::TaskSpace::kCartesian) return Eigen::Vector3d::Constant(u);
  return {u, 1.0, 1.0};  // d scaled; rho and psi are angles
}

std::unique_ptr<KinematicsLearner> make_learner(const arm::ArmModel& model,
                                                const TrialConfig& config) {
  if (config.learner == LearnerKind::kOracle) {
    return std::make_unique<OracleLearner>(model, config.task_space);
  }
  return std::make_unique<XcsfLearner>(model, config.xcsf, config.iterations,
                                       learner_output_scale(config));
}

}  // namespace xcsfarm::engine
