// Tests of lanefree/geometry.hpp: touching is not overlap, road edges.
#include <catch2/catch.hpp>
#include <lfmcts/lanefree/geometry.hpp>

using namespace lfmcts::lanefree;

namespace {
Vehicle at(double px, double py) {
  return Vehicle{.px_m = px, .py_m = py, .vx_mps = 20.0};
}
}  // namespace

TEST_CASE("geometry: rectangles overlap strictly", "[lanefree][geometry]") {
  const Vehicle a = at(100.0, 5.0);  // 3.5 x 1.6
  // Longitudinal: centres 3.5 apart touch; 3.49 overlap; 3.51 separate.
  CHECK_FALSE(vehicles_overlap(a, at(103.5, 5.0)));
  CHECK_FALSE(vehicles_overlap(a, at(96.5, 5.0)));
  CHECK(vehicles_overlap(a, at(103.25, 5.0)));
  CHECK(vehicles_overlap(a, at(96.75, 5.0)));
  CHECK_FALSE(vehicles_overlap(a, at(104.0, 5.0)));
  // Lateral: centres 1.6 apart touch (0.5*(1.6+1.6) == 1.6 - 0.0 in binary, so exact).
  const Vehicle c = at(100.0, 0.0);
  CHECK_FALSE(vehicles_overlap(c, at(100.0, 1.6)));
  CHECK_FALSE(vehicles_overlap(c, at(100.0, -1.6)));
  CHECK(vehicles_overlap(c, at(100.0, 1.5)));
  CHECK(vehicles_overlap(c, at(98.0, -1.5)));
  CHECK_FALSE(vehicles_overlap(c, at(100.0, 1.75)));
  // Corner touching and diagonal overlap.
  CHECK_FALSE(rectangles_overlap(3.5, 1.5, 3.5, 1.5));
  CHECK_FALSE(rectangles_overlap(3.0, 1.5, 3.5, 1.5));
  CHECK_FALSE(rectangles_overlap(3.5, 1.0, 3.5, 1.5));
  CHECK(rectangles_overlap(3.0, -1.0, 3.5, 1.5));
  CHECK(rectangles_overlap(-3.0, 1.0, 3.5, 1.5));
  CHECK(rectangles_overlap(0.0, 0.0, 3.5, 1.5));
  // Different sizes: half sums.
  Vehicle truck = at(106.0, 5.0);
  truck.length_m = 8.5;  // (3.5 + 8.5)/2 = 6
  CHECK_FALSE(vehicles_overlap(a, truck));
  truck.px_m = 105.5;
  CHECK(vehicles_overlap(a, truck));
}

TEST_CASE("geometry: leaving the road", "[lanefree][geometry]") {
  const Road road{};                         // 10.2 m wide
  CHECK_FALSE(leaves_road(0.8, 1.6, 10.2));  // right side exactly on the edge
  CHECK(leaves_road(0.75, 1.6, 10.2));
  CHECK(leaves_road(9.5, 1.6, 10.2));
  CHECK_FALSE(leaves_road(5.1, 1.6, 10.2));
  CHECK(leaves_road(-1.0, 1.6, 10.2));
  CHECK(leaves_road(at(10.0, 9.5), road));
  CHECK_FALSE(leaves_road(at(10.0, 2.0), road));
  // Exactly representable edge case: width 2, road 8, centre 7 -> left side at 8.
  CHECK_FALSE(leaves_road(7.0, 2.0, 8.0));
  CHECK(leaves_road(7.0 + 0x1p-40, 2.0, 8.0));
  CHECK_FALSE(leaves_road(1.0, 2.0, 8.0));
  CHECK(leaves_road(1.0 - 0x1p-40, 2.0, 8.0));
}
