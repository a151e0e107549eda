#include "engine/trial.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <utility>

#include "arm/kinematics.hpp"
#include "arm/task_space.hpp"
#include "core/binary_io.hpp"
#include "core/check.hpp"
#include "core/checksum.hpp"
#include "engine/stop.hpp"

namespace xcsfarm::engine {
namespace {

Rng stream(std::uint64_t seed, std::uint64_t a, std::uint64_t b = 0, std::uint64_t c = 0) {
  std::seed_seq seq{seed, a, b, c};
  return Rng(seq);
}

}  // namespace

void add_receptive_field_extents(ReceptiveFields& population) {
  const FieldColumn* shapes = population.column("shapes");
  if (shapes == nullptr || shapes->shape.size() != 2) return;
  const auto n = static_cast<Eigen::Index>(shapes->shape[0]);
  std::vector<double> extents(static_cast<std::size_t>(population.count * n));
  for (Eigen::Index k = 0; k < population.count; ++k) {
    const Eigen::Map<const Rows> shape(shapes->reals.data() + k * n * n, n, n);
    const Eigen::MatrixXd covariance = Eigen::MatrixXd(shape).inverse();
    for (Eigen::Index j = 0; j < n; ++j) {
      extents[static_cast<std::size_t>(k * n + j)] =
          std::min(1.0, 2.0 * std::sqrt(std::max(0.0, covariance(j, j))));
    }
  }
  FieldColumn& column = population.add_reals("extents", {static_cast<std::size_t>(n)});
  column.reals = std::move(extents);
}

namespace {

// The place of the first non-finite value of `values` (rows of `width` entries), or "".
std::string first_non_finite(const double* values, std::size_t count, std::size_t width,
                             const char* row, const char* entry) {
  for (std::size_t k = 0; k < count; ++k) {
    if (std::isfinite(values[k])) continue;
    std::string at = std::string(row) + " " + std::to_string(width > 0 ? k / width : k);
    if (width > 1) at += ", " + std::string(entry) + " " + std::to_string(k % width);
    return at + " is " + (std::isnan(values[k]) ? "nan" : values[k] > 0 ? "inf" : "-inf");
  }
  return "";
}

template <typename Record>
void require_finite_points(const std::vector<Record>& points, const char* group) {
  for (std::size_t i = 0; i < points.size(); ++i) {
    for_each_column(points[i], [&](const auto& value, const RecordColumn& column) {
      if constexpr (std::is_floating_point_v<std::remove_cvref_t<decltype(value)>>) {
        if (std::isfinite(value)) return;
        throw std::runtime_error(
            std::string("the trial's records are not finite: /") + group + "/" + column.name +
            ": point " + std::to_string(i) + " (iteration " + std::to_string(points[i].iteration) +
            ") is " +
            (std::isnan(value) ? "nan"
             : value > 0       ? "inf"
                               : "-inf") +
            "; the trial's numbers left the range of doubles, and it is not recorded");
      }
    });
  }
}

[[noreturn]] void fail_records(const std::string& where, const std::string& what) {
  throw std::runtime_error("the trial's records are not finite: " + where + ": " + what +
                           "; the trial's numbers left the range of doubles, and it is not "
                           "recorded");
}

}  // namespace

void require_finite_records(const TrialRecords& records) {
  require_finite_points(records.tests, "tests");
  require_finite_points(records.curve, "curve");
  for (const FieldColumn& c : records.population.columns) {
    if (c.integer) continue;
    const std::string at =
        first_non_finite(c.reals.data(), c.reals.size(), c.entries_per_field(), "field", "entry");
    if (!at.empty()) fail_records("/population/" + c.name, at);
  }
  const MovementTrace& m = records.movement;
  for (const auto& [name, rows] : {std::pair<const char*, const Rows*>{"q", &m.q},
                                   {"cartesian", &m.cartesian},
                                   {"egocentric", &m.egocentric}}) {
    const std::string at =
        first_non_finite(rows->data(), static_cast<std::size_t>(rows->size()),
                         static_cast<std::size_t>(rows->cols()), "step", "column");
    if (!at.empty()) fail_records(std::string("/movement/") + name, at);
  }
  const std::string at = first_non_finite(m.distance.data(), m.distance.size(), 1, "step", "");
  if (!at.empty()) fail_records("/movement/distance", at);
}

Trial::Trial(TrialConfig config) : Trial(std::move(config), nullptr, "") {}

std::vector<Trial::Body> Trial::make_bodies(const TrialConfig& config) {
  std::vector<Body> out;
  for (arm::ArmSpec& spec : bodies(config)) {
    Body b;
    b.model = std::make_unique<arm::ArmModel>(std::move(spec));
    b.controller = std::make_unique<arm::Controller>(*b.model, config.controller);
    b.centre = arm::SecondaryTask::centre(*b.model, config.null_space_gain);
    if (out.empty()) {
      Rng task_rng = stream(config.seed, 2);
      b.tasks = make_test_tasks(*b.model, config.test, task_rng);
    } else {
      b.tasks = retarget_tasks(*b.model, out.front().tasks);
    }
    out.push_back(std::move(b));
  }
  return out;
}

Trial::Trial(TrialConfig config, const ReceptiveFields* population, const std::string& source)
    : config_(std::move(config)),
      bodies_(make_bodies(config_)),
      model_(bodies_.front().model.get()),
      test_at_(test_iterations(config_)),
      learner_(population != nullptr
                   ? learner_from_population(*model_, config_, *population, source)
                   : make_learner(*model_, config_)),
      workspace_(learner_->make_workspace()),
      noise_(*model_, config_.noise),
      rng_(stream(config_.seed, 1)),
      models_(3, model_->dof()) {
  models_.reserve(static_cast<std::size_t>(config_.xcsf.max_population) + 4);
  // Every record has its place from the start: learning iterations allocate nothing.
  curve_.reserve(static_cast<std::size_t>(config_.iterations / config_.record_interval));
  tests_.reserve(test_at_.size());
  // On an arm that starts with a locked joint, the first posture holds the lock too.
  q_ = model_->has_locks() ? model_->clamp(model_->centre()) : model_->centre();
  draw_goal();
  if (population != nullptr) {
    iteration_ = config_.iterations;
    sync_body(true);
  }
}

void Trial::sync_body(bool restoring) {
  std::size_t body = 0;
  while (body < config_.events.size() && config_.events[body].at <= iteration_) ++body;
  if (body == body_) return;
  body_ = body;
  const arm::ArmModel& model = *current().model;
  learner_->body_changed(model);
  // The motors' noise on the changed body, its normal distribution's state carried over.
  const std::normal_distribution<double> normal = noise_.distribution();
  noise_ = arm::MotorNoise(model, config_.noise);
  noise_.distribution() = normal;
  if (restoring) return;
  q_ = model.clamp(q_);
  goal_ = arm::to_task(model, config_.task_space, goal_cartesian_);
}

std::unique_ptr<Trial> Trial::at_end(TrialConfig config, const ReceptiveFields& population,
                                     const std::string& source) {
  return std::unique_ptr<Trial>(new Trial(std::move(config), &population, source));
}

void Trial::draw_goal() {
  const arm::ArmModel& body = *current().model;
  arm::JointVector x(body.dof());
  // margin + (1 - 2 margin) u is u itself, bit for bit, for the default margin 0.
  const double margin = config_.babbling.goal_margin;
  for (int i = 0; i < body.dof(); ++i) x[i] = margin + (1.0 - 2.0 * margin) * unit_(rng_);
  arm::JointVector posture = body.denormalise(x);
  if (body.has_locks()) posture = body.clamp(posture);
  goal_cartesian_ = arm::end_effector(body, posture);
  goal_ = arm::to_task(body, config_.task_space, goal_cartesian_);
  goal_steps_ = 0;
}

void Trial::learning_step() {
  const arm::ArmModel& body = *current().model;
  Eigen::Vector3d xi, cartesian;
  arm::task_kinematics(body, config_.task_space, q_, xi, nullptr, &cartesian);
  const double reach = config_.babbling.reach_distance * model_->length();
  if ((cartesian - goal_cartesian_).norm() < reach || goal_steps_ >= config_.babbling.max_steps) {
    draw_goal();
  }
  ++goal_steps_;
  // The control step leaves the learner looking at q_: the prediction and the sample follow.
  control_step(plant(), *learner_, *workspace_, current().centre, q_, xi, goal_, &noise_, &rng_,
               models_, step_);
  Eigen::Vector3d xi_next;
  arm::task_kinematics(body, config_.task_space, step_.posture, xi_next, nullptr);
  const Eigen::Vector3d observed = arm::task_difference(config_.task_space, xi_next, xi);
  const arm::JointVector& motion =
      config_.learn_from == MotionSource::kCommand ? step_.commanded : step_.executed;
  const Eigen::Vector3d predicted = learner_->predict(*workspace_, motion);
  error_sum_ += (predicted - observed).cwiseAbs().mean();
  learned_ += learner_->learn(*workspace_, motion, observed, rng_) ? 1 : 0;
  ++window_;
  q_ = step_.posture;
  ++iteration_;
  if (iteration_ % config_.record_interval == 0) {
    const LearnerStatistics s = learner_->statistics();
    curve_.push_back({iteration_, s.macro, s.micro, error_sum_ / static_cast<double>(window_),
                      static_cast<double>(learned_) / static_cast<double>(window_)});
    error_sum_ = 0.0;
    learned_ = 0;
    window_ = 0;
  }
  if (body_ < config_.events.size()) sync_body(false);
}

void Trial::learn(std::int64_t iterations) {
  for (std::int64_t k = 0; k < iterations; ++k) {
    check_stop_every(k, 1024);
    learning_step();
  }
}

TestPoint Trial::test() const {
  return test(nullptr);
}

TestPoint Trial::test(std::vector<TaskOutcome>* outcomes) const {
  const EvaluationContext context{plant(), current().centre, config_.noise, config_.test,
                                  model_->length()};
  return {iteration_, run_offline_test(context, *learner_, current().tasks, config_.seed, outcomes,
                                       test_threads_)};
}

MovementTrace Trial::movement() const {
  const MovementOptions& m = config_.movement;
  MovementTrace trace;
  trace.switch_at = m.switch_at;
  // On the body of the trial's end (the movement runs after learning): the tolerance in units
  // of the first body's arm length.
  const arm::ArmModel& body = *current().model;
  const int n = body.dof();
  arm::JointVector q = arm::JointVector::Zero(n);
  for (int i = 0; i < n && i < static_cast<int>(m.start.size()); ++i) q[i] = m.start[i];
  q = body.clamp(q);
  arm::SecondaryTask preferred = current().centre;
  preferred.prefer(body, m.joint, m.angle, "/movement/joint");
  Rng rng = stream(config_.seed, 4);
  arm::MotorNoise noise(body, config_.noise);
  const Eigen::Vector3d goal = arm::to_task(body, config_.task_space, m.goal);
  const double tolerance = config_.test.success_distance * model_->length();
  trace.q.resize(m.steps, n);
  trace.cartesian.resize(m.steps, 3);
  trace.egocentric.resize(m.steps, 3);
  trace.distance.resize(static_cast<std::size_t>(m.steps));
  // The learner does not change during the movement: its constants are made once.
  const TestConstants constants(*learner_, *current().controller);
  const Plant frozen = constants.plant(plant());
  LocalModelSet models(3, n);
  constants.bind(models);
  const std::unique_ptr<LearnerWorkspace> ws = learner_->make_workspace();
  arm::MotorStep step;
  for (int t = 0; t < m.steps; ++t) {
    check_stop_every(t, 1024);
    Eigen::Vector3d xi, cartesian;
    arm::task_kinematics(body, config_.task_space, q, xi, nullptr, &cartesian);
    trace.q.row(t) = q.transpose();
    trace.cartesian.row(t) = cartesian.transpose();
    trace.egocentric.row(t) =
        arm::true_task(body, arm::TaskSpace::kEgocentric, cartesian).transpose();
    const double distance = (cartesian - m.goal).norm();
    trace.distance[static_cast<std::size_t>(t)] = distance;
    if (trace.reached_at < 0 && distance < tolerance) trace.reached_at = t;
    control_step(frozen, *learner_, *ws, t < m.switch_at ? current().centre : preferred, q, xi,
                 goal, m.noise ? &noise : nullptr, &rng, models, step);
    q = step.posture;
  }
  return trace;
}

void Trial::finish(TrialRecords& records) const {
  records.curve = curve_;
  records.population = learner_->receptive_fields();
  add_receptive_field_extents(records.population);
  records.population.sort_by_name();
}

const TestPoint& Trial::advance() {
  XCSFARM_CHECK(!done(), "the trial is already done");
  if (!test_pending()) learn(test_at_[tests_.size()] - iteration_);
  tests_.push_back(test());
  return tests_.back();
}

const TestPoint* Trial::advance(std::int64_t max_iterations) {
  XCSFARM_CHECK(!done(), "the trial is already done");
  XCSFARM_CHECK(max_iterations > 0, "advance needs a positive iteration count");
  if (test_pending()) {
    tests_.push_back(test());
    return &tests_.back();
  }
  const std::int64_t next = test_at_[tests_.size()];
  learn(std::min(max_iterations, next - iteration_));
  if (iteration_ != next) return nullptr;
  tests_.push_back(test());
  return &tests_.back();
}

TrialRecords Trial::records() {
  XCSFARM_CHECK(done(), "the trial's records are complete only once it is done");
  TrialRecords records;
  records.tests = tests_;
  if (config_.movement.enabled) records.movement = movement();
  finish(records);
  require_finite_records(records);
  return records;
}

TrialRecords Trial::run(const std::function<void(const TestPoint&)>& on_test) {
  const auto started = std::chrono::steady_clock::now();
  while (!done()) {
    const TestPoint& point = advance();
    if (on_test) on_test(point);
  }
  TrialRecords records = this->records();
  records.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return records;
}

namespace {

constexpr char kTrialMagic[8] = {'X', 'A', 'R', 'M', 'T', 'R', 'L', '\0'};
// The records are written column by column (engine/records.hpp), each as its own type.
constexpr std::uint32_t kTrialFormat = 2;

template <typename T>
std::string stream_state(const T& object) {
  std::ostringstream out;
  out.precision(17);
  out << object;
  return out.str();
}

template <typename T>
void restore_state(T& object, const std::string& text, const BinaryReader& reader) {
  std::istringstream in(text);
  in >> object;
  if (in.fail()) reader.fail("a random engine or distribution state does not parse");
}

// A record's columns in their order, each as its own type (int as 32 bits).
template <typename Record>
void put_record(BinaryWriter& w, const Record& record) {
  for_each_column(record, [&](const auto& value, const RecordColumn&) { w.put(value); });
}

template <typename Record>
void get_record(BinaryReader& r, Record& record) {
  for_each_column(record, [&](auto& value, const RecordColumn&) {
    value = r.get<std::remove_cvref_t<decltype(value)>>();
  });
}

}  // namespace

std::string Trial::save() const {
  BinaryWriter w;
  w.put<std::uint64_t>(config_.seed);
  w.put<std::int32_t>(model_->dof());
  w.put<std::int64_t>(iteration_);
  w.put<std::int32_t>(goal_steps_);
  w.put_doubles(q_);
  w.put_doubles(goal_cartesian_);
  w.put_doubles(goal_);
  w.put<double>(error_sum_);
  w.put<std::int64_t>(learned_);
  w.put<std::int64_t>(window_);
  w.put_bytes(stream_state(rng_));
  w.put_bytes(stream_state(noise_.distribution()));
  w.put_bytes(stream_state(unit_));
  w.put<std::uint64_t>(curve_.size());
  for (const CurvePoint& c : curve_) put_record(w, c);
  w.put<std::uint64_t>(tests_.size());
  for (const TestPoint& t : tests_) put_record(w, t);
  w.put_bytes(learner_->save());

  std::string image(kTrialMagic, sizeof kTrialMagic);
  const std::uint32_t format = kTrialFormat;
  image.append(reinterpret_cast<const char*>(&format), sizeof format);
  image += w.bytes();
  const std::uint64_t checksum = fnv1a64(w.bytes());
  image.append(reinterpret_cast<const char*>(&checksum), sizeof checksum);
  return image;
}

std::unique_ptr<Trial> Trial::restore(TrialConfig config, const std::string& image,
                                      const std::string& source) {
  constexpr std::size_t kHeader = sizeof kTrialMagic + sizeof(std::uint32_t);
  const BinaryReader header(image, source);
  if (image.size() < kHeader + sizeof(std::uint64_t) ||
      image.compare(0, sizeof kTrialMagic, kTrialMagic, sizeof kTrialMagic) != 0) {
    header.fail("not a trial checkpoint (bad magic or too short)");
  }
  std::uint32_t format = 0;
  std::memcpy(&format, image.data() + sizeof kTrialMagic, sizeof format);
  if (format != kTrialFormat) {
    header.fail("format version " + std::to_string(format) + ", this build reads " +
                std::to_string(kTrialFormat));
  }
  const std::string_view payload(image.data() + kHeader,
                                 image.size() - kHeader - sizeof(std::uint64_t));
  std::uint64_t checksum = 0;
  std::memcpy(&checksum, image.data() + image.size() - sizeof checksum, sizeof checksum);
  if (fnv1a64(payload) != checksum) header.fail("checksum mismatch");

  auto trial = std::make_unique<Trial>(std::move(config));
  Trial& t = *trial;
  BinaryReader r(payload, source);
  if (r.get<std::uint64_t>() != t.config_.seed) r.fail("saved under another seed");
  if (r.get<std::int32_t>() != t.model_->dof()) r.fail("saved for an arm with another dof");
  t.iteration_ = r.get<std::int64_t>();
  t.goal_steps_ = r.get<std::int32_t>();
  r.get_doubles(t.q_, t.model_->dof());
  r.get_doubles(t.goal_cartesian_, 3);
  r.get_doubles(t.goal_, 3);
  t.error_sum_ = r.get<double>();
  t.learned_ = r.get<std::int64_t>();
  t.window_ = r.get<std::int64_t>();
  restore_state(t.rng_, r.get_bytes(), r);
  restore_state(t.noise_.distribution(), r.get_bytes(), r);
  restore_state(t.unit_, r.get_bytes(), r);
  const auto curve_count = r.get<std::uint64_t>();
  if (curve_count > static_cast<std::uint64_t>(t.iteration_ / t.config_.record_interval)) {
    r.fail("more learning-curve points than iterations");
  }
  t.curve_.resize(curve_count);
  for (CurvePoint& c : t.curve_) get_record(r, c);
  const auto test_count = r.get<std::uint64_t>();
  const auto reached = static_cast<std::uint64_t>(
      std::upper_bound(t.test_at_.begin(), t.test_at_.end(), t.iteration_) - t.test_at_.begin());
  if (test_count > reached) r.fail("more test points than iterations");
  // At most the test at the current iteration may be pending (a stop request ended it).
  const bool may_be_pending = reached > 0 && t.test_at_[reached - 1] == t.iteration_;
  if (test_count + (may_be_pending ? 1 : 0) < reached) r.fail("fewer test points than iterations");
  t.tests_.resize(test_count);
  for (TestPoint& p : t.tests_) get_record(r, p);
  const std::string learner = r.get_bytes();
  t.learner_ = make_learner(*t.model_, t.config_, &learner, source);
  t.workspace_ = t.learner_->make_workspace();
  if (!r.at_end()) r.fail("trailing bytes");
  if (t.iteration_ > t.config_.iterations) r.fail("more iterations than the configuration's");
  t.sync_body(true);
  return trial;
}

}  // namespace xcsfarm::engine
