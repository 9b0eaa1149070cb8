#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <string>
#include <tuple>

#include "helpers.hpp"
#include "hpso/describe.hpp"

using namespace hpso;
using hpso::test::map_with;

TEST_CASE("value_text writes numbers as Python does") {
    CHECK(value_text(0.4) == "0.4");
    CHECK(value_text(2.0) == "2.0");
    CHECK(value_text(-3.0) == "-3.0");
    CHECK(value_text(1e-9) == "1e-09");
    CHECK(value_text(1e20) == "1e+20");
    CHECK(value_text(std::numeric_limits<double>::infinity()) == "inf");
    CHECK(value_text(std::nan("")) == "nan");
    CHECK(value_text(0.1 + 0.2) == "0.30000000000000004");  // round trip, not 6 digits
    CHECK(value_text(true) == "True");
    CHECK(value_text(std::vector<int>{0, 5}) == "[0, 5]");
    CHECK(value_text(std::string("it's")) == "'it\\'s'");
}

TEST_CASE("to_string lists every member of a config, nested configs and enums included") {
    CHECK(to_string(PsoParams{}) == "PsoParams(inertia=0.4, cognitive=2.0, social=2.0)");
    CHECK(to_string(CorridorConfig{5, 0, 2}) == "CorridorConfig(cell=5, max_expansions=0, offset=2)");
    PotentialFieldConfig field;
    field.repulsion = RepulsionForm::Centroid;
    CHECK(to_string(field).find("repulsion=RepulsionForm.CENTROID") != std::string::npos);
    PlannerConfig config;
    config.snapshot_iterations = {0, 3};
    const std::string text = to_string(config);
    CHECK(text.rfind("PlannerConfig(particles=10, vertices=8, iterations=300, ", 0) == 0);
    CHECK(text.find("pso=PsoParams(inertia=0.4, cognitive=2.0, social=2.0)") != std::string::npos);
    CHECK(text.find("corridor=CorridorConfig(cell=0, ") != std::string::npos);
    CHECK(text.find("snapshot_iterations=[0, 3])") != std::string::npos);
    // One entry per member of the struct (tests/test_configs.py compares the names).
    CHECK(std::tuple_size_v<decltype(Describe<PlannerConfig>::members())> == 27);
}

TEST_CASE("members_equal compares every member, nested ones too") {
    PlannerConfig a, b;
    CHECK(members_equal(a, b));
    b.refinement.min_gain = 0.5;
    CHECK_FALSE(members_equal(a, b));
    b = a;
    b.snapshot_iterations.push_back(1);
    CHECK_FALSE(members_equal(a, b));
    CHECK(members_equal(FitnessConfig{}, FitnessConfig{}));
}

TEST_CASE("enum labels round-trip and unknown labels are rejected") {
    CHECK(std::string(enum_label(RepulsionForm::Boundary)) == "boundary");
    CHECK(parse_enum_label<RepulsionForm>("centroid") == RepulsionForm::Centroid);
    CHECK(parse_enum_label<RepulsionForm>("BOUNDARY") == RepulsionForm::Boundary);
    CHECK_THROWS_AS((void)parse_enum_label<RepulsionForm>("sideways"), InvalidArgument);
}

TEST_CASE("result summaries name their values and leave the arrays out") {
    const Problem problem = Problem::with_default_segments(map_with(120, 80, {}), 10.0);
    CHECK(to_string(problem) ==
          "Problem(map=120x80, start=Segment(a=(0.0, 119.0), b=(79.0, 119.0)), "
          "finish=Segment(a=(0.0, 0.0), b=(79.0, 0.0)), safety_width_px=10.0)");
    PlannerConfig config;
    config.iterations = 5;
    const PlanResult result = plan(problem, config, Method::PsoNative, 3);
    const std::string text = to_string(result);
    CHECK(text.rfind("PlanResult(method='pso-native', status='found', fitness=", 0) == 0);
    CHECK(text.find("seed=3)") != std::string::npos);
    CHECK(to_string(result.best).rfind("FitnessResult(fitness=", 0) == 0);
    CHECK(to_string(RefineStats{}).rfind("RefineStats(refined=False, ", 0) == 0);
}
