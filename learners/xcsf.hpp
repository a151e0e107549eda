#pragma once
// XCSF with rotating hyperellipsoid conditions and linear recursive-least-squares predictions
// (paper section 3; Butz et al. 2008 [8]; Lanzi et al. [17]; docs/DESIGN.md section 4 for the
// facts of the authors' Java implementation that this follows).
//
// A receptive field (classifier) has a condition on the condition input x (n entries, the
// normalised posture in [0, 1]^n), an ellipsoid (learners/ellipsoid.hpp), and a linear model on the
// prediction input phi (p entries, the joint velocity scaled to order 1) with m outputs (the
// task-space velocity): y_hat = J phi (+ b with the optional offset). J (m x p) is the local
// Jacobian the controller inverts.
//
// One learning iteration (learn()):
//   1. match set M = fields whose ellipsoid contains x (learners/xcsf_matching.hpp); when empty,
//      covering (offset = y, as the Java code). During condensation, closest-classifier matching
//      instead: the nearest fields (by d^2) holding options.condensation_closest
//      micro-classifiers (0: threshold matching, and the single closest field when nothing
//      matches);
//   2. system prediction = fitness-weighted mean of the fields' predictions;
//   3. learning only from failures: when its mean absolute error over the outputs is below eps0,
//      stop here (nothing changes but the iteration counter);
//   4. update every field of M: experience, RLS weights, then error (with the updated
//      prediction, as the authors' Java implementation does) and set size by the moyenne adaptive
//      modifiee rule, then fitness from the relative accuracy;
//   5. GA in M when the numerosity-weighted mean time since its last GA exceeds theta_GA:
//      tournament selection, uniform crossover, mutation (none during condensation), offspring
//      with the parent's weights and a fresh gain matrix V0, deletion by vote (one roulette wheel
//      per call) until the offspring fit within N micro-classifiers, then GA subsumption (by a
//      parent, else a random match-set field) or insertion.
//
// Model and data are apart (as Pinocchio's Model and Data): an Xcsf is the learnt population, an
// ordinary value whose prediction, controller's view, statistics, export and save are const; an
// XcsfWorkspace is the caller's per-run data (the match set at the current input, the tracker
// that matches incrementally along a path, the GA's offspring and the update's scratch), one per
// thread. Randomness is passed in. With a workspace made for the learner, learn() allocates
// nothing: the population and the workspace are reserved for N + 4 fields.

#include <Eigen/Core>
#include <cstdint>
#include <iosfwd>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "core/local_models.hpp"
#include "core/random.hpp"
#include "core/receptive_fields.hpp"
#include "learners/xcsf_matching.hpp"
#include "learners/xcsf_options.hpp"

namespace xcsfarm::learners {

// What the linear models act on.
enum class PredictionInput {
  // phi is passed to learn() and predict() (p entries): the arm's joint velocity.
  kSeparate,
  // phi_i = x - c_i for each field i (p = n), classic XCSF function approximation; the phi
  // arguments are ignored (pass an empty vector).
  kCentredCondition,
};

struct XcsfDims {
  int condition_dim = 0;   // n: entries of x, normalised to [0, 1]
  int prediction_dim = 0;  // p: entries of phi (equal to n for kCentredCondition)
  int output_dim = 0;      // m: entries of y
  PredictionInput prediction_input = PredictionInput::kSeparate;
};

// Event counts since the start (kept in checkpoints), the evolutionary dynamics in numbers:
// covering events, GA events (two offspring each) and what became of the offspring: subsumed by an
// accurate, more general field, merged into an identical field (its numerosity grows), or
// inserted as a new field. offspring_subsumed + offspring_merged + offspring_inserted =
// 2 ga_events. match_set_sum / iterations is the mean match-set size (fields).
struct XcsfEventCounts {
  std::int64_t covering_events = 0;
  std::int64_t ga_events = 0;
  std::int64_t offspring_subsumed = 0;
  std::int64_t offspring_merged = 0;
  std::int64_t offspring_inserted = 0;
  std::int64_t match_set_sum = 0;
};

struct XcsfStatistics : XcsfEventCounts {
  int macro = 0;                         // receptive fields (macro-classifiers)
  std::int64_t micro = 0;                // numerosity sum, at most N
  std::int64_t iterations = 0;           // learn() calls so far
  std::int64_t learning_iterations = 0;  // of which triggered learning (error >= eps0)
  double learning_share = 0.0;           // learning_iterations / iterations
  bool condensing = false;
};

// The event counts as the "evolution" object of reports: covering and GA events, what became of
// the offspring, and the mean match-set size.
nlohmann::json evolution_json(const XcsfStatistics& statistics);

// The statistics of one receptive field.
struct XcsfFieldStats {
  double fitness = 0.0;
  double error = 0.0;
  double set_size = 1.0;
  std::int64_t numerosity = 1;
  std::int64_t experience = 0;
  std::int64_t time_stamp = 0;
};

class Xcsf;

// The per-run data of learning and control with an Xcsf (see the file comment): the caller owns
// one per thread and passes it to match(), learn() and the calls that read what match() found.
// It may be used with another learner; it then resizes itself once.
class XcsfWorkspace {
 public:
  XcsfWorkspace() = default;
  // Sized for `learner`: learning with it allocates nothing.
  explicit XcsfWorkspace(const Xcsf& learner);

  // The absolute error of the system prediction that the last learn() compared with its sample
  // (before any update), summed or averaged over the outputs (XcsfOptions::error_over_outputs).
  double error() const { return error_; }
  // The tracker of match(): fields examined by its last pass.
  const MatchTracker& tracker() const { return tracker_; }
  // Forgets the path: the next match() examines every field.
  void forget_path() { tracker_.reset(); }

 private:
  friend class Xcsf;
  // An offspring under construction.
  struct Child {
    std::vector<double> geometry, genome, weights, gain, rotation;
    // The parent's stretches and rotation, for mutation_shape kParent.
    std::vector<double> parent_stretches, parent_rotation;
    XcsfFieldStats stats;
    int parent = 0;  // index of the parent field, -1 once deleted
  };

  // What the workspace was sized for.
  int n_ = -1, m_ = -1, q_ = -1;
  std::int64_t capacity_ = -1;

  // The input of the open match (match()) and its match set: field indices and their d^2.
  Eigen::VectorXd x_;
  std::vector<int> match_;
  std::vector<double> d2_;
  bool open_ = false;
  MatchTracker tracker_;
  double error_ = 0.0;
  // Scratch of the update and the GA.
  std::vector<double> match_predictions_;  // |M| x m
  std::vector<double> scratch_;            // per-field accuracy or deletion votes
  std::vector<double> block_sums_;         // deletion roulette: vote sums of blocks of fields
  std::vector<double> system_, errors_, input_, v_phi_, point_;
  Child children_[2];
};

class Xcsf {
 public:
  // `total_iterations` (the learn() calls the run will make) places condensation at
  // options.condensation_start * total_iterations; 0 means condensation starts only through
  // start_condensation(). Throws InputError for invalid options or dimensions.
  Xcsf(const XcsfDims& dims, const XcsfOptions& options, std::int64_t total_iterations = 0);

  // About the bytes an Xcsf of `dims` and `options` and one workspace for it reserve for the
  // population (the fields, the matching index, the match set's scratch), all of it at
  // construction: for refusing an absurd max_population before it is allocated. In double: it
  // may exceed any integer type's range for absurd inputs.
  static double storage_bytes(const XcsfDims& dims, const XcsfOptions& options);
  // About the bytes of one workspace (a part of storage_bytes()).
  static double workspace_bytes(const XcsfDims& dims, const XcsfOptions& options);

  // ---- Reading the model at one input: a full matching pass, nothing changes ------------------

  // The system prediction (m entries) at x for input phi: fitness-weighted over the matching
  // fields, or the closest field's when none matches, or zero for an empty population. During
  // condensation (with condensation_closest > 0) over the closest-classifier match set, as learn().
  void predict(const Eigen::Ref<const Eigen::VectorXd>& x,
               const Eigen::Ref<const Eigen::VectorXd>& phi, Eigen::Ref<Eigen::VectorXd> out) const;
  Eigen::VectorXd predict(const Eigen::Ref<const Eigen::VectorXd>& x,
                          const Eigen::Ref<const Eigen::VectorXd>& phi) const;

  // The controller's view (paper section 3.2): appends to `out` (shape m x p) every matching field
  // with experience >= control_experience(), with its activity exp(-d^2) and its Jacobian (the
  // m x p weights without the offset column). During condensation (with condensation_closest >
  // 0), where no experienced field matches, the experienced fields of the closest-classifier set
  // that learn() and predict() use instead (activity below exp(-1)): covering has stopped, so
  // threshold matching alone would leave postures without any model and the controller without a
  // command (docs/REPRODUCTION.md). With options.control_fallback_always the same fallback also
  // before condensation. With `row_scale` and `column_scale` (m and p entries) every Jacobian entry
  // is rescaled, (row_scale[o] * J_ok) * column_scale[k], e.g. into the arm's units, in the one
  // pass that copies the models out.
  void local_models(const Eigen::Ref<const Eigen::VectorXd>& x, LocalModelSet& out,
                    const double* row_scale = nullptr, const double* column_scale = nullptr) const;
  int control_experience() const { return 2 * n_; }

  // ---- Learning and control along a path, with a workspace ------------------------------------
  //
  // match(x, w) finds the fields matching x once, incrementally from the workspace's previous
  // input (goal babbling and the test's movements move x a little per step); local_models(w, ...)
  // and predict(w, ...) then give exactly what local_models(x, ...) and predict(x, ...) give (bit
  // for bit), and learn(w, phi, y, rng) what learn(w, x, phi, y, rng) does. learn() ends the
  // match; the next call must match again.

  void match(const Eigen::Ref<const Eigen::VectorXd>& x, XcsfWorkspace& w) const;
  void local_models(const XcsfWorkspace& w, LocalModelSet& out, const double* row_scale = nullptr,
                    const double* column_scale = nullptr) const;
  // The same models and activities by reference: each appended with out.append_constant(exp(-d^2),
  // i) for field i, whose Jacobian the caller's table holds (model_jacobian()).
  void local_model_keys(const XcsfWorkspace& w, LocalModelSet& out) const;
  // Field i's Jacobian as local_models() gives it (with the same scales, or none), into `out`
  // (m x p, column-major).
  void model_jacobian(int i, const double* row_scale, const double* column_scale,
                      double* out) const;
  void predict(const XcsfWorkspace& w, const Eigen::Ref<const Eigen::VectorXd>& phi,
               Eigen::Ref<Eigen::VectorXd> out) const;
  // Learns from the sample (x of the open match, phi: p or empty for kCentredCondition, y: m).
  // Returns whether learning was triggered (the system prediction missed y by eps0 or more).
  bool learn(XcsfWorkspace& w, const Eigen::Ref<const Eigen::VectorXd>& phi,
             const Eigen::Ref<const Eigen::VectorXd>& y, Rng& rng);
  // The same at x, matched afresh by a full pass (inputs that jump: a data set in random order).
  bool learn(XcsfWorkspace& w, const Eigen::Ref<const Eigen::VectorXd>& x,
             const Eigen::Ref<const Eigen::VectorXd>& phi,
             const Eigen::Ref<const Eigen::VectorXd>& y, Rng& rng);

  // Starts condensation now (also done automatically, see the constructor): reproduction without
  // crossover and mutation, closest-field matching instead of covering, and (with
  // condensation_gain_boost) V0 added to every field's RLS gain matrix.
  void start_condensation();
  bool condensing() const { return condensing_; }

  XcsfStatistics statistics() const;
  // The population as named columns (core/receptive_fields.hpp): centres (K x n), stretches
  // (K x n), angles (K x n(n-1)/2, rad), shapes (K x n x n: D = A^T A of eq. 5), jacobians
  // (K x m x p: J in output units per prediction-input unit), offsets (K x m, or K x 0 without
  // the offset term), numerosity and experience (K, integers), fitness, error, set_size (K);
  // attributes condition_dim, prediction_dim, output_dim and offset (0 or 1).
  ReceptiveFields export_population() const;
  // A learner that answers match(), local_models() and predict() exactly as the one whose
  // export_population() gave `population` did after `total_iterations` learn() calls (in
  // condensation when they passed its start): for testing a stored population (`xcsf-arm
  // retest`). What the export leaves out is set afresh (RLS gains V0, time stamps, event counts),
  // so learning from it does not continue the original run. Throws InputError naming `source` and
  // the column for a population of other dimensions, one whose shapes do not follow from its
  // stretches and angles under `options` (another engine or configuration), or invalid values.
  static Xcsf from_population(const XcsfDims& dims, const XcsfOptions& options,
                              std::int64_t total_iterations, const ReceptiveFields& population,
                              const std::string& source);
  int macro_size() const { return static_cast<int>(stats_.size()); }
  std::int64_t micro_size() const { return micro_; }
  std::int64_t iterations() const { return iteration_; }
  std::int64_t capacity() const { return capacity_; }
  const XcsfDims& dims() const { return dims_; }
  const XcsfOptions& options() const { return options_; }

  // Exact binary image of the whole learner (options, counters, population) with a format
  // version and an FNV-1a checksum; restore() continues bit-identically. Throws InputError naming
  // `source` for a truncated, corrupt or incompatible image. Images of the previous format (5)
  // are read too.
  void save(std::ostream& out) const;
  std::string save_to_string() const;
  static Xcsf restore(std::istream& in, const std::string& source = "checkpoint");
  static Xcsf restore_from_string(const std::string& bytes,
                                  const std::string& source = "checkpoint");

 private:
  friend class XcsfWorkspace;
  using FieldStats = XcsfFieldStats;
  using Child = XcsfWorkspace::Child;
  class Io;

  // Per-field blocks.
  const double* centre(int i) const { return geometry_.data() + i * geo_stride_; }
  const double* half_widths(int i) const { return centre(i) + n_; }
  const double* shape(int i) const { return centre(i) + 2 * n_; }
  const double* stretches(int i) const { return genome_.data() + i * gen_stride_; }
  const double* angles(int i) const { return stretches(i) + n_; }
  const double* weights(int i) const { return weights_.data() + i * w_stride_; }
  double* weights(int i) { return weights_.data() + i * w_stride_; }
  double* gain(int i) { return gains_.data() + i * v_stride_; }
  FieldGeometry field_geometry() const { return {geometry_.data(), geo_stride_, macro_size()}; }

  // Sizes `w` for this learner (once; nothing when it fits).
  void prepare(XcsfWorkspace& w) const;
  template <typename F>
  void for_each_match(const double* x, F&& f) const {
    index_.for_each_match(x, field_geometry(), f);
  }
  // Field i's geometry changed: the index follows, and so does `keep`'s tracker.
  void sync_box(int i, MatchTracker* keep);
  int closest(const double* x) const;
  // The prediction input of field i (q entries) into `out`.
  void field_input(int i, const double* x, const double* phi, double* out) const;
  // Field i's prediction (m entries) into `out`.
  void field_predict(int i, const double* x, const double* phi, double* out) const;
  // Adds weight * field i's prediction to `out` (m entries).
  void field_accumulate(int i, const double* x, const double* phi, double weight,
                        double* out) const;
  // Whether learning and prediction use the closest-classifier set instead of threshold matching.
  bool closest_matching() const;
  void predict_closest(const double* x, const double* phi, double* out) const;
  // predict()'s threshold path, with `accumulate(weighted, sum, weight_sum)` summing the
  // (fitness- or equally) weighted predictions of the matching fields and returning their count.
  template <typename Accumulate>
  void predict_threshold(const double* x, const double* phi, double* out,
                         Accumulate&& accumulate) const;
  // sink(i, d2) for every model of the controller's view at x, in local_models()'s order, with
  // `match(f)` calling f(i, d2) for every matching field in index order.
  template <typename Match, typename Sink>
  void control_models(const double* x, Match&& match, Sink&& sink) const;
  // The match set of w's open match() as a `match(f)` of control_models().
  static auto remembered_match(const XcsfWorkspace& w) {
    return [&w](auto&& f) {
      for (std::size_t a = 0; a < w.match_.size(); ++a) f(w.match_[a], w.d2_[a]);
    };
  }
  void copy_model(int i, double d2, LocalModelSet& out, const double* row_scale,
                  const double* column_scale) const;
  // Whether the controller's view falls back to the closest-classifier set where no experienced
  // field matches (during condensation, or always with control_fallback_always), and that
  // fallback: sink(i, d2) for each of the set's experienced fields.
  bool control_falls_back() const;
  template <typename Sink>
  void closest_fallback(const double* x, Sink&& sink) const;
  // One learning iteration at w's input; `matched`: w's match set is the threshold match set at
  // that input (match()), unchanged since.
  bool learn_at(XcsfWorkspace& w, const double* phi, const double* y, Rng& rng, bool matched);
  void form_match_set(XcsfWorkspace& w) const;
  int closest_set(const double* x, int* out) const;
  void form_closest_set(XcsfWorkspace& w) const;
  void cover(XcsfWorkspace& w, const double* y, Rng& rng);
  void reset_gain(double* v) const;
  double accuracy(double error) const;
  void system_prediction(XcsfWorkspace& w, const double* phi) const;
  void update_match_set(XcsfWorkspace& w, const double* phi, const double* y);
  template <int Q, int M>
  void update_fields(XcsfWorkspace& w, const double* phi, const double* y);
  void run_ga(XcsfWorkspace& w, Rng& rng);
  int select_parent(const XcsfWorkspace& w, Rng& rng) const;
  void init_child(Child& child, int parent) const;
  void crossover(Child& a, Child& b, Rng& rng) const;
  void mutate(Child& child, Rng& rng) const;
  void shift_offset(Child& child, double sign) const;
  void finish_child(Child& child) const;
  bool can_subsume(int i) const;
  bool subsumes(int i, const Child& child, double* scratch) const;
  int find_identical(const XcsfWorkspace& w, const Child& child, bool in_match_set) const;
  void place_child(XcsfWorkspace& w, const Child& child, Rng& rng);
  void append_field(const double* geometry, const double* genome, const double* weights,
                    const double* gain, const FieldStats& stats, MatchTracker* keep);
  // Deletes micro-classifiers by vote until `count` more fit within N.
  void make_room(XcsfWorkspace& w, int count, Rng& rng);
  void remove_field(XcsfWorkspace& w, int i);
  void reserve_storage();

  XcsfDims dims_;
  XcsfOptions options_;
  int n_ = 0, p_ = 0, m_ = 0, q_ = 0;  // q = p (+ 1 with the offset term)
  int geo_stride_ = 0;                 // centre (n), half-widths (n), shape A (n x n row-major)
  int gen_stride_ = 0;                 // stretches (n), angles (n(n-1)/2)
  int w_stride_ = 0;                   // weights (m x q column-major; the first m*p entries are J)
  int v_stride_ = 0;                   // RLS gain V (q x q column-major)
  std::int64_t capacity_ = 0;
  int integral_nu_ = -1;  // nu when it is an integer in [0, 64] (accuracy by multiplication)
  std::vector<double> stay_out_;  // (1 - tau)^k, k = 0..N (tournament entry)

  std::vector<double> geometry_, genome_, weights_, gains_;
  std::vector<FieldStats> stats_;
  // Copies of the fields' geometry for fast matching (derived from geometry_, not saved).
  MatchIndex index_;
  std::int64_t micro_ = 0;
  std::int64_t iteration_ = 0;
  std::int64_t learning_iterations_ = 0;
  XcsfEventCounts events_;
  std::int64_t condensation_iteration_ = -1;  // learn() index after which condensation starts
  bool condensing_ = false;
};

}  // namespace xcsfarm::learners
