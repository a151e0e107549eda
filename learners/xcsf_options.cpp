#include "learners/xcsf_options.hpp"

#include "core/json_reader.hpp"

namespace xcsfarm::learners {

std::vector<InputProblem> validate(const XcsfOptions& o, const std::string& pointer) {
  std::vector<InputProblem> problems;
  const auto rule = [&](bool ok, const char* key, const std::string& text) {
    if (!ok) problems.push_back({pointer + "/" + key, text});
  };
  rule(o.max_population >= 1, "max_population", "must be at least 1");
  rule(o.eps0 > 0, "eps0", "must be greater than 0");
  rule(o.alpha > 0 && o.alpha <= 1, "alpha", "must be in (0, 1]");
  rule(o.nu >= 0, "nu", "must be at least 0");
  rule(o.beta > 0 && o.beta <= 1, "beta", "must be in (0, 1]");
  rule(o.delta >= 0 && o.delta <= 1, "delta", "must be in [0, 1]");
  rule(o.chi >= 0 && o.chi <= 1, "chi", "must be in [0, 1]");
  rule(o.mu >= 0 && o.mu <= 1, "mu", "must be in [0, 1]");
  rule(o.tau > 0 && o.tau <= 1, "tau", "must be in (0, 1]");
  rule(o.theta_ga >= 0, "theta_ga", "must be at least 0");
  rule(o.theta_del >= 0, "theta_del", "must be at least 0");
  rule(o.theta_sub >= 0, "theta_sub", "must be at least 0");
  rule(o.condensation_start >= 0 && o.condensation_start <= 1, "condensation_start",
       "must be in [0, 1]");
  rule(o.rls_init > 0, "rls_init", "must be greater than 0");
  rule(o.rls_lambda > 0 && o.rls_lambda <= 1, "rls_lambda", "must be in (0, 1]");
  rule(o.cover_stretch_min > 0, "cover_stretch_min", "must be greater than 0");
  rule(o.cover_stretch_max >= o.cover_stretch_min, "cover_stretch_max",
       "must be at least cover_stretch_min");
  rule(o.condensation_closest >= 0 && o.condensation_closest <= kMaxCondensationClosest,
       "condensation_closest", "must be in [0, " + std::to_string(kMaxCondensationClosest) + "]");
  rule(o.stats_window >= 1, "stats_window", "must be at least 1");
  rule(!o.control_fallback_always || o.condensation_closest > 0, "control_fallback_always",
       "needs condensation_closest > 0 (the fallback is the closest-classifier set)");
  return problems;
}

XcsfOptions xcsf_options_from_json(const nlohmann::json& j, const std::string& pointer,
                                   const XcsfOptions& defaults) {
  XcsfOptions o = defaults;
  std::vector<InputProblem> problems;
  JsonReader r(j, pointer, problems);
  if (r.ok()) {
    r.integer("max_population", o.max_population, at_least(1));
    r.number("eps0", o.eps0, greater_than(0));
    r.number("alpha", o.alpha, in_half_open(0, 1));
    r.number("nu", o.nu, at_least(0));
    r.number("beta", o.beta, in_half_open(0, 1));
    r.number("delta", o.delta, in_closed(0, 1));
    r.number("chi", o.chi, in_closed(0, 1));
    r.number("mu", o.mu, in_closed(0, 1));
    r.number("tau", o.tau, in_half_open(0, 1));
    r.number("theta_ga", o.theta_ga, at_least(0));
    r.number("theta_del", o.theta_del, at_least(0));
    r.number("theta_sub", o.theta_sub, at_least(0));
    r.number("condensation_start", o.condensation_start, in_closed(0, 1));
    r.number("rls_init", o.rls_init, greater_than(0));
    r.number("rls_lambda", o.rls_lambda, in_half_open(0, 1));
    r.boolean("learn_only_from_failures", o.learn_only_from_failures);
    r.boolean("offset", o.offset);
    r.number("cover_stretch_min", o.cover_stretch_min, greater_than(0));
    r.number("cover_stretch_max", o.cover_stretch_max, greater_than(0));
    r.integer("condensation_closest", o.condensation_closest,
              in_closed(0, kMaxCondensationClosest));
    r.integer("stats_window", o.stats_window, at_least(1));
    r.boolean("a_priori_error", o.a_priori_error);
    r.boolean("offspring_gain_reset", o.offspring_gain_reset);
    r.boolean("condensation_gain_boost", o.condensation_gain_boost);
    r.boolean("control_fallback_always", o.control_fallback_always);
    r.finish();
  }
  if (problems.empty()) problems = validate(o, pointer);
  if (!problems.empty()) throw InputError(std::move(problems));
  return o;
}

nlohmann::json to_json(const XcsfOptions& o) {
  return {{"max_population", o.max_population},
          {"eps0", o.eps0},
          {"alpha", o.alpha},
          {"nu", o.nu},
          {"beta", o.beta},
          {"delta", o.delta},
          {"chi", o.chi},
          {"mu", o.mu},
          {"tau", o.tau},
          {"theta_ga", o.theta_ga},
          {"theta_del", o.theta_del},
          {"theta_sub", o.theta_sub},
          {"condensation_start", o.condensation_start},
          {"rls_init", o.rls_init},
          {"rls_lambda", o.rls_lambda},
          {"learn_only_from_failures", o.learn_only_from_failures},
          {"offset", o.offset},
          {"cover_stretch_min", o.cover_stretch_min},
          {"cover_stretch_max", o.cover_stretch_max},
          {"condensation_closest", o.condensation_closest},
          {"stats_window", o.stats_window},
          {"a_priori_error", o.a_priori_error},
          {"offspring_gain_reset", o.offspring_gain_reset},
          {"condensation_gain_boost", o.condensation_gain_boost},
          {"control_fallback_always", o.control_fallback_always}};
}

}  // namespace xcsfarm::learners
