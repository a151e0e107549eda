#pragma once
// Every parameter of the XCSF learner (paper section 3, footnote 6; DESIGN.md section 4) in one
// options struct whose defaults are the paper's values, one validator, and a 1:1 JSON mapping that
// rejects unknown keys and out-of-range values naming the field (STYLE.md item 4).
//
// JSON names are the paper's symbols: {"max_population": 2000, "eps0": 0.001, "theta_ga": 200,
// ...}.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/errors.hpp"

namespace xcsfarm::learners {

// The largest condensation_closest (closest-classifier matching uses a fixed-size buffer).
inline constexpr int kMaxCondensationClosest = 64;

struct XcsfOptions {
  // N: the most micro-classifiers (numerosity sum) the population may hold. Paper: 500 or 2000.
  int max_population = 2000;
  // eps0: target error, in output units (paper: 0.001 m per step). A receptive field whose error
  // is below it is accurate; a system prediction within it triggers no learning.
  double eps0 = 0.001;
  // alpha and nu: accuracy kappa = 1 if eps < eps0, else alpha (eps / eps0)^-nu.
  double alpha = 1.0;
  double nu = 5.0;
  // beta: learning rate of fitness, and the floor of the moyenne adaptive modifiee rate
  // max(1 / experience, beta) of error and set-size estimates.
  double beta = 0.1;
  // delta: a field whose fitness per micro-classifier is below delta * the population's mean
  // fitness (and whose experience is at least theta_del) gets a larger deletion vote.
  double delta = 0.1;
  // chi: probability of uniform crossover per GA event.
  double chi = 1.0;
  // mu: per-allele mutation probability (centre, stretches and angles). The authors' Java default
  // is 1 / (2n + n(n-1)/2), one allele per offspring on average (0.2 for n = 2).
  double mu = 1.0 / 42.0;
  // tau: tournament selection; every micro-classifier of the match set enters with probability tau.
  double tau = 0.4;
  // theta_GA: the GA runs in a match set when the numerosity-weighted mean time since its last GA
  // exceeds this many iterations.
  double theta_ga = 200.0;
  // theta_del: experience a field needs before its low fitness raises its deletion vote.
  double theta_del = 20.0;
  // theta_sub: experience a field needs (with error below eps0) to subsume an offspring.
  double theta_sub = 20.0;
  // Condensation starts after this fraction of the total iterations (paper: 450,000 of 500,000).
  // 1 never starts it automatically.
  double condensation_start = 0.9;
  // V0 = rls_init * I: initial RLS gain matrix; also added to the diagonal when condensation
  // starts (unless condensation_gain_boost is false).
  double rls_init = 1000.0;
  // lambda: RLS forgetting factor in (0, 1]; 1 forgets nothing.
  double rls_lambda = 1.0;
  // Learning only from failures (paper section 3.2): a sample whose system prediction is within
  // eps0 changes nothing. false gives classic XCSF, which learns from every sample.
  bool learn_only_from_failures = true;
  // Whether each linear model has a constant offset term besides the Jacobian (weights m x (p +
  // 1)). Off by default: the velocity kinematics y = J(q) q_dot have no constant term, and on a
  // synthetic velocity-kinematics problem the offset made the error slightly worse (see
  // learners/README.md).
  bool offset = false;
  // Covering draws each stretch (semi-axis length, in normalised condition units) uniformly in
  // [cover_stretch_min, cover_stretch_max] (DESIGN.md section 4: [0.01, 1]).
  double cover_stretch_min = 0.01;
  double cover_stretch_max = 1.0;
  // Number of recent learn() calls over which statistics() averages the error and learning share.
  int stats_window = 1000;
  // Closest-classifier matching during condensation (the authors' Java XCSF, compaction type 1):
  // the match set is the fields of highest activity exp(-d^2), nearest first, until their
  // numerosities sum to at least this many micro-classifiers (Java default 20), whether or not they
  // match. 0 keeps threshold matching and uses the single closest field only when nothing matches.
  int condensation_closest = 20;  // at most kMaxCondensationClosest
  // Which prediction a field's error estimate compares with the sample: false (the authors' Java
  // XCSF, as issue 3 read it) the prediction after this sample's RLS update (a-posteriori); true
  // the prediction before it (a-priori, as XCS, Wilson's XCSF and xcsf-dev/xcsf do).
  bool a_priori_error = false;
  // Whether an offspring's RLS gain matrix starts afresh at V0 (true, the authors' Java XCSF as
  // issue 3 read it) or is copied from its parent (false), so that a young field is as stiff as
  // the parent whose weights it carries.
  bool offspring_gain_reset = true;
  // Whether condensation's start adds V0 to every field's gain matrix (true, as issue 3 read the
  // authors' Java XCSF: the models become adaptive again) or leaves the gains alone (false). With
  // the a-priori error the boost inflates every error estimate at once (issue 4).
  bool condensation_gain_boost = true;
  // Where the controller's view (Xcsf::local_models()) finds no experienced matching field, it
  // falls back to the experienced fields of the closest-classifier set (condensation_closest
  // micro-classifiers, which must then be > 0): false (the default) only during condensation,
  // when covering has stopped; true at every iteration. With small covering (cover_stretch_max
  // 0.3) most postures have no field with the controller's 2n samples before condensation, and
  // without the fallback the controller gets no command there (issue 4, REPRODUCTION.md).
  bool control_fallback_always = false;
};

// Every violated rule of `options`, each named by its JSON pointer below `pointer`.
std::vector<InputProblem> validate(const XcsfOptions& options, const std::string& pointer = "");

// Reads the fields present in `j` over `defaults`; throws InputError listing every problem (wrong
// types, unknown keys, validate()'s rules), each named by its JSON pointer below `pointer`.
XcsfOptions xcsf_options_from_json(const nlohmann::json& j, const std::string& pointer = "",
                                   const XcsfOptions& defaults = {});

nlohmann::json to_json(const XcsfOptions& options);

}  // namespace xcsfarm::learners
