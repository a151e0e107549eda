#pragma once
// XCSF with rotating hyperellipsoid conditions and linear recursive-least-squares predictions
// (paper section 3; Butz et al. 2008 [8]; Lanzi et al. [17]; DESIGN.md section 4 for the facts of
// the authors' Java implementation that this follows).
//
// A receptive field (classifier) has a condition on the condition input x (n entries, the
// normalised posture in [0, 1]^n), an ellipsoid (learners/ellipsoid.hpp), and a linear model on the
// prediction input phi (p entries, the joint velocity scaled to order 1) with m outputs (the
// task-space velocity): y_hat = J phi (+ b with the optional offset). J (m x p) is the local
// Jacobian the controller inverts.
//
// One learning iteration (learn()):
//   1. match set M = fields whose ellipsoid contains x (vectorised bounding-box prefilter, then
//      the exact test with early exit); when empty, covering (offset = y, as the Java code). During
//      condensation, closest-classifier matching instead: the nearest fields (by d^2) holding
//      options.condensation_closest micro-classifiers (0: threshold matching, and the single
//      closest field when nothing matches);
//   2. system prediction = fitness-weighted mean of the fields' predictions;
//   3. learning only from failures: when its mean absolute error over the outputs is below eps0,
//      stop here (nothing changes but the iteration counter and the statistics);
//   4. update every field of M: experience, RLS weights, then error (with the updated
//      prediction, as the authors' Java implementation does) and set size by the moyenne adaptive
//      modifiee rule, then fitness from the relative accuracy;
//   5. GA in M when the numerosity-weighted mean time since its last GA exceeds theta_GA:
//      tournament selection, uniform crossover, mutation (none during condensation), offspring
//      with the parent's weights and a fresh gain matrix V0, deletion by vote (one roulette wheel
//      per call) until the offspring fit within N micro-classifiers, then GA subsumption (by a
//      parent, else a random match-set field) or insertion.
//
// The learner is an ordinary value: prediction, the controller's view, statistics, export and save
// are const. Randomness is passed in (the caller owns the RNG). After construction (and after
// restore()), learn() allocates nothing: the population and every workspace are reserved for
// N + 4 fields. A copy holds only what the original held, so it allocates while it regrows.

#include <Eigen/Core>
#include <cstdint>
#include <iosfwd>
#include <string>
#include <utility>
#include <vector>

#include "core/local_models.hpp"
#include "core/random.hpp"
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
  // Over the last min(iterations, stats_window) learn() calls: the mean absolute error of the
  // system prediction (before learning, averaged over the outputs) and the share that learnt.
  double recent_mae = 0.0;
  double recent_learning_share = 0.0;
  bool condensing = false;
};

// The population for analysis, one row per receptive field (HDF5-friendly plain arrays).
struct PopulationExport {
  using Rows = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  int condition_dim = 0, prediction_dim = 0, output_dim = 0;
  bool offset = false;
  Rows centres;    // K x n, normalised condition units
  Rows stretches;  // K x n, semi-axis lengths
  Rows angles;     // K x n(n-1)/2, rad
  Rows shapes;     // K x n*n: D = A^T A of eq. 5, row-major
  Rows jacobians;  // K x m*p: J (m x p) row-major, output units per prediction-input unit
  Rows offsets;    // K x m (0 columns without the offset term)
  std::vector<std::int64_t> numerosity, experience;
  std::vector<double> fitness, error, set_size;
};

class Xcsf;

// Incremental matching along a path of nearby inputs (issue 6), such as the postures of one
// movement: for each field the tracker remembers how far (Euclidean, in the condition space) x
// may travel from where the field was last examined before it could match. A later pass examines
// only the fields whose distance the path has used up; every other field is proven not to match,
// by the bounding box (the box lies around the ellipsoid) and by |A (x' - c)| >= |A (x - c)| -
// ||A||_2 |x' - x| with ||A||_2 = 1 / (shortest semi-axis). The matching fields, their d^2 and
// their order are exactly those of a full pass, with margins far above rounding. A tracker is the
// caller's (per thread); it rebinds itself to a learner whose fields changed since its last use,
// so it is never stale, only slower for the one pass that rebinds. Inputs that jump far on every
// call (a data set in random order) gain nothing: use the untracked calls there.
class MatchTracker {
 public:
  // Forgets everything: the next pass examines every field.
  void reset() { owner_ = nullptr; }
  // Fields the last pass examined (the others were proven not to match).
  int examined() const { return examined_; }

 private:
  friend class Xcsf;
  const Xcsf* owner_ = nullptr;
  std::uint64_t version_ = 0;  // the owner's geometry version this tracker is valid for
  double path_ = 0.0;          // path length so far (sum of the steps between passes)
  std::vector<double> x_;      // the input of the last pass
  std::vector<double> clear_;  // field i cannot match while path_ < clear_[i]
  int examined_ = 0;
};

class Xcsf {
 public:
  // `total_iterations` (the learn() calls the run will make) places condensation at
  // options.condensation_start * total_iterations; 0 means condensation starts only through
  // start_condensation(). Throws InputError for invalid options or dimensions.
  Xcsf(const XcsfDims& dims, const XcsfOptions& options, std::int64_t total_iterations = 0);

  // One learning sample (x: n, phi: p or empty for kCentredCondition, y: m). Returns whether
  // learning was triggered (the system prediction missed y by eps0 or more).
  bool learn(const Eigen::Ref<const Eigen::VectorXd>& x,
             const Eigen::Ref<const Eigen::VectorXd>& phi,
             const Eigen::Ref<const Eigen::VectorXd>& y, Rng& rng);

  // The system prediction (m entries) at x for input phi: fitness-weighted over the matching
  // fields, or the closest field's when none matches, or zero for an empty population. During
  // condensation (with condensation_closest > 0) over the closest-classifier match set, as learn().
  void predict(const Eigen::Ref<const Eigen::VectorXd>& x,
               const Eigen::Ref<const Eigen::VectorXd>& phi, Eigen::Ref<Eigen::VectorXd> out) const;
  Eigen::VectorXd predict(const Eigen::Ref<const Eigen::VectorXd>& x,
                          const Eigen::Ref<const Eigen::VectorXd>& phi) const;

  // The controller's view (paper section 3.2): appends to `out` (shape m x p) every matching field
  // with experience >= control_experience(), with its activity exp(-d^2) and its Jacobian (the
  // m x p weights without the offset column), in the learner's raw units. During condensation
  // (with condensation_closest > 0), where no experienced field matches, the experienced fields
  // of the closest-classifier set that learn() and predict() use instead (activity below exp(-1)):
  // covering has stopped, so threshold matching alone would leave postures without any model and
  // the controller without a command. (Measured in issue 4, REPRODUCTION.md: the closest set at
  // every posture cost reach at N = 2,000; threshold matching alone cost most of it at N = 500.)
  // With options.control_fallback_always the same fallback also before condensation.
  void local_models(const Eigen::Ref<const Eigen::VectorXd>& x, LocalModelSet& out) const;
  // The same with every Jacobian entry rescaled: (row_scale[o] * J_ok) * column_scale[k] (m and
  // p entries), e.g. into the arm's units, in the one pass that copies the models out.
  void local_models(const Eigen::Ref<const Eigen::VectorXd>& x, LocalModelSet& out,
                    const double* row_scale, const double* column_scale) const;
  // The same (bit for bit) through `tracker`, for a sequence of nearby inputs: see MatchTracker.
  void local_models(const Eigen::Ref<const Eigen::VectorXd>& x, LocalModelSet& out,
                    const double* row_scale, const double* column_scale,
                    MatchTracker& tracker) const;
  int control_experience() const { return 2 * n_; }

  // One goal-babbling iteration at x with a single matching pass. begin_step(x) forms the match
  // set; then step_local_models(), step_predict(phi) and learn_step(phi, y) give exactly what
  // local_models(x), predict(x, phi) and learn(x, phi, y) give (bit for bit), in that order, with
  // nothing else changing the learner in between; learn_step() ends the step. (The separate calls
  // would match three times: issue 6 measured matching as most of a learning iteration.) During
  // condensation with closest-classifier matching the calls go their own way, as the separate ones.
  // Successive steps are matched incrementally (MatchTracker): goal babbling moves x a little per
  // iteration.
  void begin_step(const Eigen::Ref<const Eigen::VectorXd>& x);
  void step_local_models(LocalModelSet& out, const double* row_scale = nullptr,
                         const double* column_scale = nullptr) const;
  void step_predict(const Eigen::Ref<const Eigen::VectorXd>& phi,
                    Eigen::Ref<Eigen::VectorXd> out) const;
  bool learn_step(const Eigen::Ref<const Eigen::VectorXd>& phi,
                  const Eigen::Ref<const Eigen::VectorXd>& y, Rng& rng);

  // Starts condensation now (also done automatically, see the constructor): reproduction without
  // crossover and mutation, closest-field matching instead of covering, and V0 added to every
  // field's RLS gain matrix.
  void start_condensation();
  bool condensing() const { return condensing_; }

  XcsfStatistics statistics() const;
  PopulationExport export_population() const;
  int macro_size() const { return static_cast<int>(stats_.size()); }
  std::int64_t micro_size() const { return micro_; }
  std::int64_t iterations() const { return iteration_; }
  const XcsfDims& dims() const { return dims_; }
  const XcsfOptions& options() const { return options_; }

  // Exact binary image of the whole learner (options, counters, statistics window, population)
  // with a format version and an FNV-1a checksum; restore() continues bit-identically. Throws
  // InputError naming `source` for a truncated, corrupt or incompatible image.
  void save(std::ostream& out) const;
  std::string save_to_string() const;
  static Xcsf restore(std::istream& in, const std::string& source = "checkpoint");
  static Xcsf restore_from_string(const std::string& bytes,
                                  const std::string& source = "checkpoint");

 private:
  struct FieldStats {
    double fitness = 0.0;
    double error = 0.0;
    double set_size = 1.0;
    std::int64_t numerosity = 1;
    std::int64_t experience = 0;
    std::int64_t time_stamp = 0;
  };
  // An offspring under construction (GA workspace).
  struct Child {
    std::vector<double> geometry, genome, weights, gain, rotation;
    FieldStats stats;
    int parent = 0;  // index of the parent field, -1 once deleted
  };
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

  double match_distance_of(int i, const double* x) const;
  template <int N, typename F>
  void match_fixed(const double* x, F&& f) const;
  template <typename F>
  void for_each_match(const double* x, F&& f) const;
  template <int N, typename F>
  void match_tracked_fixed(const double* x, MatchTracker& tracker, F&& f) const;
  // for_each_match() through `tracker`: the same fields, d^2 and order.
  template <typename F>
  void for_each_match_tracked(const double* x, MatchTracker& tracker, F&& f) const;
  void bind_tracker(const double* x, MatchTracker& tracker) const;
  template <typename Match>
  void local_models_with(const double* x, LocalModelSet& out, const double* row_scale,
                         const double* column_scale, Match&& match) const;
  void sync_box(int i);
  void rebuild_boxes();
  int closest(const double* x) const;
  // The prediction input of field i (q entries) into `out`.
  void field_input(int i, const double* x, const double* phi, double* out) const;
  // Field i's prediction (m entries) into `out`.
  void field_predict(int i, const double* x, const double* phi, double* out) const;
  // Adds weight * field i's prediction to `out` (m entries).
  void field_accumulate(int i, const double* x, const double* phi, double weight,
                        double* out) const;
  // Sums (fitness- or equally) weighted predictions of the matching fields into `out`; returns
  // how many matched and the weight sum.
  int accumulate_matching(const double* x, const double* phi, bool weighted, double* out,
                          double& weight_sum) const;

  template <typename Accumulate>
  void predict_threshold(const double* x, const double* phi, double* out,
                         Accumulate&& accumulate) const;
  void copy_model(int i, double d2, LocalModelSet& out, const double* row_scale,
                  const double* column_scale) const;
  // Whether the controller's view falls back to the closest-classifier set where no experienced
  // field matches (during condensation, or always with control_fallback_always), and that
  // fallback: the set's experienced fields appended to `out`.
  bool control_falls_back() const;
  void append_closest_fallback(const double* x, LocalModelSet& out, const double* row_scale,
                               const double* column_scale) const;
  bool step_shares_matching() const;
  bool learn_at(const double* x, const double* phi, const double* y, Rng& rng, bool matched);
  void form_match_set(const double* x);
  int closest_set(const double* x, int* out) const;
  void form_closest_set(const double* x);
  void cover(const double* x, const double* y, Rng& rng);
  void reset_gain(double* v) const;
  double accuracy(double error) const;
  void system_prediction(const double* x, const double* phi, double* out);
  void update_match_set(const double* x, const double* phi, const double* y);
  template <int Q, int M>
  void update_fields(const double* x, const double* phi, const double* y);
  void run_ga(const double* x, Rng& rng);
  int select_parent(Rng& rng) const;
  void init_child(Child& child, int parent);
  void crossover(Child& a, Child& b, Rng& rng);
  void mutate(Child& child, Rng& rng);
  void shift_offset(Child& child, double sign) const;
  void finish_child(Child& child);
  bool can_subsume(int i) const;
  bool subsumes(int i, const Child& child);
  int find_identical(const Child& child, bool in_match_set) const;
  void place_child(const Child& child, const double* x, Rng& rng);
  void append_field(const double* geometry, const double* genome, const double* weights,
                    const double* gain, const FieldStats& stats);
  // Deletes micro-classifiers by vote until `count` more fit within N.
  void make_room(int count, Rng& rng);
  void remove_field(int i);
  void record(double error, bool learned);
  void reserve_storage();

  XcsfDims dims_;
  XcsfOptions options_;
  int n_ = 0, p_ = 0, m_ = 0, q_ = 0;  // q = p (+ 1 with the offset term)
  int geo_stride_ = 0;                 // centre (n), half-widths (n), shape A (n x n row-major)
  int gen_stride_ = 0;                 // stretches (n), angles (n(n-1)/2)
  int w_stride_ = 0;                   // weights (m x q column-major; the first m*p entries are J)
  int v_stride_ = 0;                   // RLS gain V (q x q column-major)
  std::int64_t capacity_ = 0;
  int integral_nu_ = -1;
  std::vector<double> stay_out_;  // (1 - tau)^k, k = 0..N (tournament entry)  // nu when it is an
                                  // integer in [0, 64] (accuracy by multiplication)

  std::vector<double> geometry_, genome_, weights_, gains_;
  std::vector<FieldStats> stats_;
  // Structure-of-arrays copies for the vectorised bounding-box prefilter: entry j * capacity_ + i
  // is coordinate j of field i's centre and half-width (derived from geometry_, not saved).
  // box_radius2_[i]: the squared longest semi-axis of field i (bounding sphere, with a margin).
  // box_shape_[e * capacity_ + i]: entry e of field i's A (row-major), for the dense exact test.
  std::vector<double> box_centre_, box_half_, box_radius2_, box_shape_;
  // box_lipschitz_[i]: an upper bound of ||A_i||_2 (1 / the shortest semi-axis, with a margin):
  // how fast d grows with the distance x moves (MatchTracker).
  std::vector<double> box_lipschitz_;
  // Changes (to a value never used before, by any learner) whenever a field's geometry does.
  std::uint64_t geometry_version_ = 0;
  std::int64_t micro_ = 0;
  std::int64_t iteration_ = 0;
  std::int64_t learning_iterations_ = 0;
  XcsfEventCounts events_;
  std::int64_t condensation_iteration_ = -1;  // learn() index after which condensation starts
  bool condensing_ = false;
  std::vector<double> window_error_;
  std::vector<std::uint8_t> window_learned_;
  std::int64_t window_next_ = 0, window_count_ = 0;

  // Workspaces (contents are not part of the state).
  std::vector<int> match_;
  // The open goal-babbling step (begin_step()): its x and the d^2 of each field of match_.
  Eigen::VectorXd step_x_;
  std::vector<double> step_d2_;
  bool step_open_ = false;
  MatchTracker step_tracker_;              // begin_step()'s, kept in step with every field change
  std::vector<double> match_predictions_;  // |M| x m
  std::vector<double> scratch_;            // per-field accuracy or deletion votes
  std::vector<double> block_sums_;         // deletion roulette: vote sums of blocks of fields
  std::vector<double> system_, error_, input_, v_phi_, point_;
  Child children_[2];
};

}  // namespace xcsfarm::learners
