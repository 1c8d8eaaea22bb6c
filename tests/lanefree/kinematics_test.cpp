// Tests of lanefree/kinematics.hpp to the last bit (all values exactly representable).
#include <catch2/catch.hpp>
#include <lfmcts/lanefree/kinematics.hpp>

using namespace lfmcts::lanefree;

TEST_CASE("kinematics: double integrator on both axes, bit for bit", "[lanefree][kinematics]") {
  // T = 0.25: T^2/2 = 0.03125.
  const Kinematics k{100.0, 5.0, 20.0, 0.5};
  const Kinematics n = integrate(k, 2.0, -1.0, 0.25);
  CHECK(n.vx_mps == 20.5);    // 20 + 2*0.25
  CHECK(n.px_m == 105.0625);  // 100 + 20*0.25 + 2*0.03125
  CHECK(n.vy_mps == 0.25);    // 0.5 - 1*0.25
  CHECK(n.py_m == 5.09375);   // 5 + 0.5*0.25 - 0.03125
  const Kinematics b = integrate(k, -5.0, 1.0, 0.25);
  CHECK(b.vx_mps == 18.75);
  CHECK(b.px_m == 104.84375);  // 100 + 5 - 5*0.03125
  CHECK(b.vy_mps == 0.75);
  CHECK(b.py_m == 5.15625);
  // Lateral speed may be negative (rightward).
  const Kinematics r = integrate({0.0, 5.0, 0.0, -0.5}, 0.0, -1.0, 0.25);
  CHECK(r.vy_mps == -0.75);
  CHECK(r.py_m == 4.84375);  // 5 - 0.125 - 0.03125
}

TEST_CASE("kinematics: vx is clamped at 0 after the exact stopping distance",
          "[lanefree][kinematics]") {
  // v = 0.25, a = -2: v + aT = -0.25 < 0, so the vehicle stops after v^2/(2|a|) = 0.015625 m.
  const Kinematics s = integrate({10.0, 3.0, 0.25, 0.0}, -2.0, 0.0, 0.25);
  CHECK(s.vx_mps == 0.0);
  CHECK(s.px_m == 10.015625);
  // v = 1, a = -5: 1 - 1.25 < 0, stops after 1/10 m (same expression as the implementation).
  const Kinematics t = integrate({0.0, 3.0, 1.0, 0.0}, -5.0, 0.0, 0.25);
  CHECK(t.vx_mps == 0.0);
  CHECK(t.px_m == 1.0 * 1.0 / 10.0);
  // Exactly reaching 0 inside the step is the unclamped case: v = 1.25, a = -5.
  const Kinematics e = integrate({0.0, 3.0, 1.25, 0.0}, -5.0, 0.0, 0.25);
  CHECK(e.vx_mps == 0.0);
  CHECK(e.px_m == 0.15625);  // 1.25*0.25 - 5*0.03125
  // Standing still and braking: stays put, never reverses.
  const Kinematics z = integrate({7.0, 3.0, 0.0, 0.0}, -5.0, 0.0, 0.25);
  CHECK(z.vx_mps == 0.0);
  CHECK(z.px_m == 7.0);
  // Repeated braking never makes vx negative.
  Kinematics m{0.0, 3.0, 3.0, 0.0};
  for (int i = 0; i < 20; ++i) {
    const double before = m.px_m;
    m = integrate(m, -5.0, 0.0, 0.25);
    CHECK(m.vx_mps >= 0.0);
    CHECK(m.px_m >= before);
  }
  CHECK(m.px_m == Approx(0.9));  // total stopping distance 3^2 / 10
}

TEST_CASE("kinematics: advance moves a Vehicle and keeps its other fields",
          "[lanefree][kinematics]") {
  Vehicle v{.px_m = 100.0,
            .py_m = 5.0,
            .vx_mps = 20.0,
            .vy_mps = 0.5,
            .length_m = 4.0,
            .width_m = 2.0,
            .desired_speed_mps = 33.0,
            .id = 9};
  const Vehicle w = advanced(v, 2.0, -1.0, 0.25);
  advance(v, 9 /* accelerate/right = {2, -1} */, 0.25);
  CHECK(v.px_m == 105.0625);
  CHECK(v.py_m == 5.09375);
  CHECK(v.vx_mps == 20.5);
  CHECK(v.vy_mps == 0.25);
  CHECK(v.length_m == 4.0);
  CHECK(v.width_m == 2.0);
  CHECK(v.desired_speed_mps == 33.0);
  CHECK(v.id == 9);
  CHECK(w.px_m == v.px_m);
  CHECK(w.py_m == v.py_m);
  CHECK_THROWS_AS(advance(v, 15, 0.25), std::out_of_range);
}
