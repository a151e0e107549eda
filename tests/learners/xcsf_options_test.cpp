#include "learners/xcsf_options.hpp"

#include <gtest/gtest.h>

namespace xcsfarm::learners {
namespace {

std::string problems_of(const nlohmann::json& j) {
  try {
    xcsf_options_from_json(j, "/learner");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(XcsfOptions, DefaultsAreThePapersValues) {
  const XcsfOptions o;
  EXPECT_EQ(o.alpha, 1.0);
  EXPECT_EQ(o.beta, 0.1);
  EXPECT_EQ(o.delta, 0.1);
  EXPECT_EQ(o.nu, 5.0);
  EXPECT_EQ(o.chi, 1.0);
  EXPECT_EQ(o.mu, 1.0 / 42.0);
  EXPECT_EQ(o.theta_del, 20.0);
  EXPECT_EQ(o.theta_sub, 20.0);
  EXPECT_EQ(o.eps0, 0.001);
  EXPECT_EQ(o.theta_ga, 200.0);
  EXPECT_EQ(o.tau, 0.4);
  EXPECT_EQ(o.condensation_start, 0.9);
  EXPECT_EQ(o.rls_init, 1000.0);
  EXPECT_EQ(o.rls_lambda, 1.0);
  EXPECT_TRUE(o.learn_only_from_failures);
  EXPECT_TRUE(validate(o).empty());
}

TEST(XcsfOptions, JsonRoundTripsAndReadsThePapersNames) {
  XcsfOptions o;
  o.max_population = 500;
  o.eps0 = 0.01;
  o.theta_ga = 50;
  o.offset = true;
  o.a_priori_error = true;
  o.offspring_gain_reset = false;
  o.condensation_gain_boost = false;
  o.control_fallback_always = true;
  const XcsfOptions back = xcsf_options_from_json(to_json(o));
  EXPECT_EQ(to_json(back), to_json(o));
  EXPECT_FALSE(back.condensation_gain_boost);
  EXPECT_TRUE(back.control_fallback_always);
  const XcsfOptions read = xcsf_options_from_json(
      nlohmann::json::parse(R"({"max_population": 6400, "eps0": 0.01, "theta_ga": 50,
                                "condensation_start": 0.5})"));
  EXPECT_EQ(read.max_population, 6400);
  EXPECT_EQ(read.eps0, 0.01);
  EXPECT_EQ(read.theta_ga, 50);
  EXPECT_EQ(read.condensation_start, 0.5);
  EXPECT_EQ(read.beta, 0.1);  // absent: default
}

TEST(XcsfOptions, ErrorsNameTheField) {
  EXPECT_NE(problems_of({{"thetaGA", 50}}).find("/learner/thetaGA: unknown key"),
            std::string::npos);
  EXPECT_NE(problems_of({{"beta", 1.5}}).find("/learner/beta: must be in ("), std::string::npos);
  EXPECT_NE(problems_of({{"max_population", 0}}).find("/learner/max_population"),
            std::string::npos);
  EXPECT_NE(problems_of({{"max_population", 2.5}}).find("must be an integer"), std::string::npos);
  EXPECT_NE(problems_of({{"eps0", "small"}}).find("/learner/eps0: must be a number"),
            std::string::npos);
  EXPECT_NE(problems_of({{"offset", 1}}).find("/learner/offset: must be a boolean"),
            std::string::npos);
  EXPECT_NE(problems_of({{"cover_stretch_min", 0.5}, {"cover_stretch_max", 0.2}})
                .find("/learner/cover_stretch_max: must be at least cover_stretch_min"),
            std::string::npos);
  EXPECT_NE(problems_of({{"condensation_closest", 65}}).find("/learner/condensation_closest"),
            std::string::npos);
  EXPECT_NE(problems_of({{"control_fallback_always", true}, {"condensation_closest", 0}})
                .find("/learner/control_fallback_always: needs condensation_closest > 0"),
            std::string::npos);
  EXPECT_TRUE(problems_of({{"control_fallback_always", true}}).empty());
  EXPECT_NE(problems_of(nlohmann::json::array()).find("/learner: must be an object"),
            std::string::npos);
  // Every problem is reported, not only the first.
  const std::string both = problems_of({{"tau", 0}, {"rls_lambda", 2}});
  EXPECT_NE(both.find("/learner/tau"), std::string::npos);
  EXPECT_NE(both.find("/learner/rls_lambda"), std::string::npos);
}

}  // namespace
}  // namespace xcsfarm::learners
