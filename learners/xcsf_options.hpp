#pragma once
// Every parameter of the XCSF learner (paper section 3, footnote 6; docs/DESIGN.md section 4) in
// one options struct whose defaults are the paper's values. Each field is described once, in
// Described<XcsfOptions> below (its JSON name, group, doc, unit and range); the JSON reader and
// writer, the validator, the manifest schema and the options reference (docs/OPTIONS.md) are
// derived from that description (core/fields.hpp). JSON names are the paper's symbols:
// {"max_population": 2000, "eps0": 0.001, "theta_ga": 200, ...}.

#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/errors.hpp"
#include "core/fields.hpp"
#include "learners/ellipsoid.hpp"

namespace xcsfarm::learners {

// The largest condensation_closest (closest-classifier matching uses a fixed-size buffer).
inline constexpr int kMaxCondensationClosest = 64;

// How a field's absolute errors over its m outputs make its error (and the system prediction's
// error that learning only from failures compares with eps0).
enum class OutputError { kSum, kMean };
// Whose shape moves a mutated offspring's centre (c += R S u).
enum class MutationShape { kParent, kOffspring };
// When the GA runs in a match set: mean time since its last GA >= theta_GA, or > theta_GA.
enum class GaTrigger { kAtLeast, kExceeds };
// The deletion wheel's votes within one call of deletion.
enum class DeletionVotes { kFixed, kUpdated };

struct XcsfOptions {
  // The paper's parameters (footnote 6).
  int max_population = 2000;  // N
  double eps0 = 0.001;
  double alpha = 1.0;
  double nu = 5.0;
  double beta = 0.1;
  double delta = 0.1;
  double chi = 1.0;
  double mu = 1.0 / 42.0;
  double tau = 0.4;
  double theta_ga = 200.0;
  double theta_del = 20.0;
  double theta_sub = 20.0;
  double condensation_start = 0.9;
  bool learn_only_from_failures = true;
  // What the paper leaves to its references; the authors' Java XCSF's values.
  double rls_init = 1000.0;
  double rls_lambda = 1.0;
  double cover_stretch_min = 0.01;
  double cover_stretch_max = 1.0;
  int condensation_closest = 20;  // at most kMaxCondensationClosest
  // The authors' Java XCSF's semantics, where this learner once differed (docs/DESIGN.md section
  // 4). A stored configuration that lacks one of these keys was learnt with the other value
  // (kStoredDefaults below).
  OutputError error_over_outputs = OutputError::kSum;
  RotationOrder rotation_order = RotationOrder::kDescending;
  MutationShape mutation_shape = MutationShape::kParent;
  GaTrigger ga_trigger = GaTrigger::kAtLeast;
  DeletionVotes deletion_votes = DeletionVotes::kFixed;
  double containment_tolerance = 0.0;
  // Experimental switches: alternatives measured against the defaults (docs/REPRODUCTION.md).
  bool offset = false;
  bool a_priori_error = false;
  bool offspring_gain_reset = true;
  bool condensation_gain_boost = true;
  bool control_fallback_always = false;
  bool young_field_gate = false;
};

// Every violated rule of `options`, each named by its JSON pointer below `pointer`.
std::vector<InputProblem> validate(const XcsfOptions& options, const std::string& pointer = "");

// Reads the fields present in `j` over `defaults`; throws InputError listing every problem (wrong
// types, unknown keys, ranges, the rules across fields), each named by its JSON pointer below
// `pointer`.
XcsfOptions xcsf_options_from_json(const nlohmann::json& j, const std::string& pointer = "",
                                   const XcsfOptions& defaults = {});

nlohmann::json to_json(const XcsfOptions& options);

// `stored`, the JSON of options that this or an earlier engine wrote (a study's resolved
// configuration, a checkpoint), with every key of kStoredDefaults it lacks set to the value that
// engine used: an option whose default changed is never switched on for a run it did not start.
nlohmann::json with_stored_defaults(nlohmann::json stored);

}  // namespace xcsfarm::learners

namespace xcsfarm {

template <>
struct EnumNames<learners::OutputError> {
  static constexpr std::array<std::pair<std::string_view, learners::OutputError>, 2> kNames = {
      {{"sum", learners::OutputError::kSum}, {"mean", learners::OutputError::kMean}}};
};
template <>
struct EnumNames<learners::RotationOrder> {
  static constexpr std::array<std::pair<std::string_view, learners::RotationOrder>, 2> kNames = {
      {{"descending", learners::RotationOrder::kDescending},
       {"ascending", learners::RotationOrder::kAscending}}};
};
template <>
struct EnumNames<learners::MutationShape> {
  static constexpr std::array<std::pair<std::string_view, learners::MutationShape>, 2> kNames = {
      {{"parent", learners::MutationShape::kParent},
       {"offspring", learners::MutationShape::kOffspring}}};
};
template <>
struct EnumNames<learners::GaTrigger> {
  static constexpr std::array<std::pair<std::string_view, learners::GaTrigger>, 2> kNames = {
      {{"at_least", learners::GaTrigger::kAtLeast}, {"exceeds", learners::GaTrigger::kExceeds}}};
};
template <>
struct EnumNames<learners::DeletionVotes> {
  static constexpr std::array<std::pair<std::string_view, learners::DeletionVotes>, 2> kNames = {
      {{"fixed", learners::DeletionVotes::kFixed}, {"updated", learners::DeletionVotes::kUpdated}}};
};

// A key whose value, when a stored configuration lacks it, is `json` (JSON text) instead of the
// struct's default: the value the engine that wrote the configuration used.
struct StoredDefault {
  const char* key;
  const char* json;
};

template <>
struct Described<learners::XcsfOptions> {
  using Options = learners::XcsfOptions;
  static constexpr const char* kName = "xcsf";
  static constexpr const char* kDoc =
      "XCSF options (paper section 3, footnote 6; learners/xcsf_options.hpp): the paper's "
      "parameters by their symbols, and the authors' Java XCSF's values where the paper is silent.";

  template <typename Self, typename Visit>
  static void fields(Self& o, Visit&& visit) {
    constexpr FieldGroup paper = FieldGroup::kPaper, protocol = FieldGroup::kProtocol,
                         experimental = FieldGroup::kExperimental;
    visit(o.max_population,
          Field("max_population", paper,
                "N: the most micro-classifiers (numerosity sum) the population may hold; the "
                "paper runs 500 and 2000")
              .unit("micro-classifiers")
              .at_least(1));
    visit(o.eps0,
          Field("eps0", paper,
                "eps0: target error. A receptive field whose error is below it is "
                "accurate; a system prediction within it of the sample triggers no learning")
              .unit("learner length unit per step (learner_length_unit)")
              .greater_than(0));
    visit(o.alpha, Field("alpha", paper,
                         "alpha: accuracy kappa = 1 if eps <= eps0, else alpha (eps / eps0)^-nu")
                       .in_left_open(0, 1));
    visit(o.nu, Field("nu", paper, "nu: exponent of the accuracy function").at_least(0));
    visit(o.beta, Field("beta", paper,
                        "beta: learning rate of fitness, and the floor of the rate "
                        "max(1 / experience, beta) at which error and set-size estimates average "
                        "(a plain mean over the first 1 / beta updates)")
                      .in_left_open(0, 1));
    visit(o.delta, Field("delta", paper,
                         "delta: a field whose fitness per micro-classifier is below delta times "
                         "the population's mean (and whose experience is at least theta_del) gets "
                         "a larger deletion vote")
                       .in_closed(0, 1));
    visit(
        o.chi,
        Field("chi", paper, "chi: probability of uniform crossover per GA event").in_closed(0, 1));
    visit(o.mu, Field("mu", paper,
                      "mu: per-allele mutation probability (centre, stretches and angles); the "
                      "default 1/42 is the authors' 1 / (2n + n(n-1)/2) for n = 7, one allele per "
                      "offspring on average")
                    .in_closed(0, 1));
    visit(o.tau, Field("tau", paper,
                       "tau: tournament selection; every micro-classifier of the match set enters "
                       "with probability tau")
                     .in_left_open(0, 1));
    visit(o.theta_ga, Field("theta_ga", paper,
                            "theta_GA: the GA runs in a match set when the numerosity-weighted "
                            "mean time since its last GA exceeds this")
                          .unit("iterations")
                          .at_least(0));
    visit(o.theta_del, Field("theta_del", paper,
                             "theta_del: experience a field needs before its low fitness raises "
                             "its deletion vote")
                           .unit("learning updates")
                           .at_least(0));
    visit(o.theta_sub, Field("theta_sub", paper,
                             "theta_sub: experience a field needs (with error below eps0) to "
                             "subsume an offspring")
                           .unit("learning updates")
                           .at_least(0));
    visit(o.condensation_start,
          Field("condensation_start", paper,
                "condensation starts after this fraction of the iterations (paper: 450,000 of "
                "500,000); 1 never starts it")
              .unit("fraction of iterations")
              .in_closed(0, 1));
    visit(o.learn_only_from_failures,
          Field("learn_only_from_failures", paper,
                "learning only from failures (paper section 3.2): a sample whose system "
                "prediction is within eps0 changes nothing; false gives classic XCSF"));
    visit(o.rls_init, Field("rls_init", protocol,
                            "V0 = rls_init I: the initial RLS gain matrix; also added to every "
                            "field's gain when condensation starts (condensation_gain_boost)")
                          .greater_than(0));
    visit(o.rls_lambda,
          Field("rls_lambda", protocol, "lambda: RLS forgetting factor; 1 forgets nothing")
              .in_left_open(0, 1));
    visit(o.cover_stretch_min,
          Field("cover_stretch_min", protocol,
                "covering draws each stretch (semi-axis) uniformly in [cover_stretch_min, "
                "cover_stretch_max]")
              .unit("normalised condition units")
              .greater_than(0));
    visit(o.cover_stretch_max,
          Field("cover_stretch_max", protocol, "upper end of the covering stretch range")
              .unit("normalised condition units")
              .greater_than(0));
    visit(o.condensation_closest,
          Field("condensation_closest", protocol,
                "closest-classifier matching during condensation (the Java XCSF's compaction): "
                "the match set is the most active fields until their numerosities sum to this, "
                "whether they match or not; 0 keeps threshold matching")
              .unit("micro-classifiers")
              .in_closed(0, learners::kMaxCondensationClosest));
    visit(o.error_over_outputs,
          Field("error_over_outputs", experimental,
                "how a field's absolute errors over its m outputs make its error, compared with "
                "eps0 for its accuracy and for subsumption, and the system prediction's error that "
                "learning only from failures compares with eps0: their sum (the authors' Java "
                "XCSF, so eps0 bounds the summed error) or their mean (eps0 m times as large)")
              .note("A configuration stored before this option existed was learnt with `mean`."));
    visit(o.rotation_order,
          Field("rotation_order", experimental,
                "the order of the Givens rotations of an ellipsoid (learners/ellipsoid.hpp): "
                "descending R = G(n-2,n-1) ... G(0,1) (the authors' Java XCSF) or ascending R = "
                "G(0,1) ... G(n-2,n-1); it decides which joint a freshly covered field is tight "
                "in")
              .note("A configuration stored before this option existed was learnt with "
                    "`ascending`."));
    visit(o.mutation_shape,
          Field("mutation_shape", experimental,
                "whose shape R S moves a mutated offspring's centre: its parent's, from before "
                "crossover (the authors' Java XCSF, whose crossover leaves the transform as it "
                "was), or the offspring's own after crossover")
              .note("A configuration stored before this option existed was learnt with "
                    "`offspring`."));
    visit(o.ga_trigger,
          Field("ga_trigger", experimental,
                "the GA runs in a match set when the numerosity-weighted mean time since its last "
                "GA is at least theta_GA (`at_least`, the authors' Java XCSF) or exceeds it "
                "(`exceeds`)")
              .note("A configuration stored before this option existed was learnt with "
                    "`exceeds`."));
    visit(o.deletion_votes,
          Field("deletion_votes", experimental,
                "one call of deletion spins one roulette wheel until enough micro-classifiers "
                "are gone: `fixed` keeps every field's vote as it was at the call's start and "
                "spins again when it lands on a field already emptied (the authors' Java XCSF); "
                "`updated` recomputes a victim's vote after each deletion")
              .note("A configuration stored before this option existed was learnt with "
                    "`updated`."));
    visit(o.containment_tolerance,
          Field("containment_tolerance", experimental,
                "subsumption's containment test accepts an axis end point of the offspring at "
                "d^2 <= 1 + this in the subsumer (0: the authors' Java XCSF, where rounding may "
                "leave an exact copy outside; 1e-12 counts copies as contained)")
              .at_least(0)
              .note("A configuration stored before this option existed was learnt with 1e-12."));
    visit(o.offset, Field("offset", experimental,
                          "each linear model has a constant offset term besides the Jacobian; "
                          "`xcsf-arm fit` turns it on for classic XCSF on centred inputs")
                        .note("Off for the arm: y = J(q) q_dot has no constant term, and the "
                              "offset made the error slightly worse (research/learners.md)."));
    visit(o.a_priori_error,
          Field("a_priori_error", experimental,
                "a field's error estimate compares the sample with the prediction before its RLS "
                "update (as XCS and Wilson's XCSF); false, the default, with the prediction after "
                "it (the authors' Java XCSF)"));
    visit(o.offspring_gain_reset,
          Field("offspring_gain_reset", experimental,
                "an offspring's RLS gain matrix starts afresh at V0 (the default, the authors' "
                "Java XCSF); false copies the parent's, so a young field is as stiff as the "
                "parent whose weights it carries"));
    visit(o.condensation_gain_boost,
          Field("condensation_gain_boost", experimental,
                "condensation's start adds V0 to every field's RLS gain matrix (the default, the "
                "authors' Java XCSF); false leaves the gains alone"));
    visit(o.control_fallback_always,
          Field("control_fallback_always", experimental,
                "where no experienced field matches a posture, the controller's view falls back "
                "to the experienced fields of the closest-classifier set at every iteration; "
                "false, the default, only during condensation, when covering has stopped"));
    visit(o.young_field_gate,
          Field("young_field_gate", experimental,
                "fields younger than 1/beta updates take no part in fitness sharing and, while an "
                "older field matches, none in parent selection; false, the default, lets every "
                "field share and compete"));
  }

  // What a stored configuration without the key was learnt with (learners::with_stored_defaults).
  static constexpr StoredDefault kStoredDefaults[] = {
      {"error_over_outputs", "\"mean\""},  {"rotation_order", "\"ascending\""},
      {"mutation_shape", "\"offspring\""}, {"ga_trigger", "\"exceeds\""},
      {"deletion_votes", "\"updated\""},   {"containment_tolerance", "1e-12"},
  };

  static constexpr RetiredKey kRetired[] = {
      {"stats_window",
       "a trial's learning curve averages over record_interval, and `xcsf-arm fit` reports its "
       "training error over the last 1,000 samples"},
  };

  static constexpr CrossRule<Options> kCrossRules[] = {
      {"cover_stretch_max", "must be at least cover_stretch_min",
       [](const Options& o) { return o.cover_stretch_max >= o.cover_stretch_min; }},
      {"control_fallback_always",
       "needs condensation_closest > 0 (the fallback is the closest-classifier set)",
       [](const Options& o) { return !o.control_fallback_always || o.condensation_closest > 0; }},
  };
};

}  // namespace xcsfarm
