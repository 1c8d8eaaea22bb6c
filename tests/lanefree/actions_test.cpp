// Tests of lanefree/actions.hpp: the one index order, names, accelerations.
#include <catch2/catch.hpp>
#include <lfmcts/lanefree/actions.hpp>
#include <set>
#include <string>

using namespace lfmcts::lanefree;

TEST_CASE("actions: index = 3*ix + iy over ax {-5,-2,0,2,5} and ay {-1,0,1}",
          "[lanefree][actions]") {
  for (std::size_t ix = 0; ix < 5; ++ix)
    for (std::size_t iy = 0; iy < 3; ++iy) {
      const lfmcts::Action a = action_index(ix, iy);
      CHECK(a == 3 * ix + iy);
      CHECK(acceleration(a).ax_mps2 == longitudinal_accelerations_mps2[ix]);
      CHECK(acceleration(a).ay_mps2 == lateral_accelerations_mps2[iy]);
    }
  CHECK(neutral_action == 7);
  CHECK(acceleration(7) == Acceleration{0.0, 0.0});
  CHECK(acceleration(0) == Acceleration{-5.0, -1.0});
  CHECK(acceleration(4) == Acceleration{-2.0, 0.0});
  CHECK(acceleration(11) == Acceleration{2.0, 1.0});
  CHECK(acceleration(14) == Acceleration{5.0, 1.0});
}

TEST_CASE("actions: names are unique, readable and round-trip", "[lanefree][actions]") {
  CHECK(action_name(0) == "brake-hard/right");
  CHECK(action_name(4) == "brake/straight");
  CHECK(action_name(7) == "keep/straight");
  CHECK(action_name(11) == "accelerate/left");
  CHECK(action_name(14) == "accelerate-hard/left");
  std::set<std::string> names;
  for (lfmcts::Action a = 0; a < action_count; ++a) {
    names.insert(std::string(action_name(a)));
    REQUIRE(action_from_name(action_name(a)).has_value());
    CHECK(*action_from_name(action_name(a)) == a);
    // The lateral word agrees with the sign of ay: -1 right, +1 left.
    const std::string name(action_name(a));
    const double ay = acceleration(a).ay_mps2;
    CHECK((ay < 0) == name.ends_with("/right"));
    CHECK((ay > 0) == name.ends_with("/left"));
  }
  CHECK(names.size() == action_count);
  CHECK_FALSE(action_from_name("reverse/left").has_value());
}

TEST_CASE("actions: out-of-range indices throw", "[lanefree][actions]") {
  CHECK_THROWS_AS(acceleration(15), std::out_of_range);
  CHECK_THROWS_WITH(action_name(99), Catch::Contains("99") && Catch::Contains("0 .. 14"));
}
