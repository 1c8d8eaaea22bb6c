// The replay's data: events found from positions, kept frames, the encoding, the HTML file.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <lfmcts/replay/replay.hpp>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "helpers.hpp"

using namespace hwtest;
namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

namespace {

std::vector<std::uint8_t> unbase64(const std::string& s) {
  static const std::string table =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::vector<std::uint8_t> out;
  std::uint32_t acc = 0;
  int bits = 0;
  for (const char c : s) {
    if (c == '=') break;
    const auto v = table.find(c);
    REQUIRE(v != std::string::npos);
    acc = (acc << 6) | static_cast<std::uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<std::uint8_t>(acc >> bits));
    }
  }
  return out;
}

std::vector<double> channel(const json& c) {
  const std::vector<std::uint8_t> b = unbase64(c["u16"].get<std::string>());
  std::vector<double> out;
  for (std::size_t i = 0; i + 1 < b.size(); i += 2)
    out.push_back(c["min"].get<double>() + (b[i] | (b[i + 1] << 8)) * c["scale"].get<double>());
  return out;
}

std::vector<std::uint32_t> u32(const std::string& s) {
  const std::vector<std::uint8_t> b = unbase64(s);
  std::vector<std::uint32_t> out;
  for (std::size_t i = 0; i + 3 < b.size(); i += 4)
    out.push_back(b[i] | (b[i + 1] << 8) | (b[i + 2] << 16) | (std::uint32_t{b[i + 3]} << 24));
  return out;
}

hw::ReplayVehicle rv(std::uint32_t id, double x, double y, double vx = 25.0) {
  return {.id = id, .x_m = x, .y_m = y, .vx_mps = vx, .desired_speed_mps = 25.0};
}

}  // namespace

TEST_CASE("replay: base64 of the RFC 4648 test vectors", "[highway][replay]") {
  auto b64 = [](std::string_view s) {
    return hw::detail::base64(
        std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()));
  };
  CHECK(b64("") == "");
  CHECK(b64("f") == "Zg==");
  CHECK(b64("fo") == "Zm8=");
  CHECK(b64("foo") == "Zm9v");
  CHECK(b64("foob") == "Zm9vYg==");
  CHECK(b64("fooba") == "Zm9vYmE=");
  CHECK(b64("foobar") == "Zm9vYmFy");
}

TEST_CASE("replay: a 16-bit channel is within half a step, round values exact",
          "[highway][replay]") {
  std::vector<double> v = {0.0, 25.0, 499.9999, 123.4567, 2.5, 77.77};
  const json c = hw::detail::quantised_channel(v);
  const std::vector<double> back = channel(c);
  REQUIRE(back.size() == v.size());
  const double scale = c["scale"].get<double>();
  CHECK(scale <= 2.0 * 500.0 / 65535.0);
  for (std::size_t i = 0; i < v.size(); ++i) CHECK(std::abs(back[i] - v[i]) <= scale / 2);
  CHECK(back[0] == 0.0);
  CHECK(back[1] == 25.0);
  CHECK(back[4] == 2.5);
  // A constant channel and a negative range.
  const std::vector<double> same(3, -4.25);
  for (const double b : channel(hw::detail::quantised_channel(same))) CHECK(b == -4.25);
  const std::vector<double> neg = {-5.0, -2.0, 0.0, 2.0, 5.0};
  const std::vector<double> nb = channel(hw::detail::quantised_channel(neg));
  for (std::size_t i = 0; i < neg.size(); ++i) CHECK(nb[i] == neg[i]);
}

TEST_CASE("replay: two vehicles 1 m apart at equal speed are one gap collision, no collision",
          "[highway][replay]") {
  hw::ReplayBuilder b;
  for (std::uint64_t s = 0; s < 5; ++s) {
    const double x = 100.0 + 25.0 * 0.25 * static_cast<double>(s);
    const std::vector<hw::ReplayVehicle> vs = {rv(1, x + 4.5, 5.0), rv(2, x, 5.3)};
    b.add_step(s, 0.25 * static_cast<double>(s), vs);
  }
  REQUIRE(b.events().size() == 1);
  const hw::ReplayEvent& e = b.events()[0];
  CHECK(e.kind == hw::ReplayEvent::Kind::gap);
  CHECK(e.step == 0);
  CHECK(e.rear_id == 2);
  CHECK(e.front_id == 1);
  CHECK(e.gap_m == Approx(1.0));
  CHECK(e.x_m == Approx(102.25));
  CHECK(e.zone == hw::Zone::road);  // the rear vehicle at 100 m
}

TEST_CASE("replay: an event's zone is its rear vehicle's, split at the run's entrance zone",
          "[highway][replay]") {
  // Rear at 49.9 m (entrance), front 1 m ahead at 54.4 m; and a pair whose rear is at 50 m.
  const std::vector<hw::ReplayVehicle> vs = {rv(1, 54.4, 2.0), rv(2, 49.9, 2.0), rv(3, 54.5, 8.0),
                                             rv(4, 50.0, 8.0)};
  hw::ReplayBuilder b;
  b.add_step(0, 0.0, vs);
  REQUIRE(b.events().size() == 2);
  for (const hw::ReplayEvent& e : b.events())
    CHECK(e.zone == (e.rear_id == 2 ? hw::Zone::entrance : hw::Zone::road));
  const json j = b.to_json(json::object());
  CHECK(j["counts"]["entrance_gap_collisions"] == 1);
  CHECK(j["entrance_zone_m"] == 50.0);
  // A zone of 60 m, as a run's summary.json would give it, takes both.
  const json summary = {{"config", {{"metrics", {{"entrance_zone_m", 60.0}}}}}};
  CHECK(hw::replay_entrance_zone_m(summary, "s.json") == 60.0);
  CHECK(hw::replay_entrance_zone_m(json::object(), "s.json") == 50.0);  // older runs
  CHECK_THROWS_WITH(
      hw::replay_entrance_zone_m({{"config", {{"metrics", {{"entrance_zone_m", -1}}}}}}, "s.json"),
      "s.json: config.metrics.entrance_zone_m = -1: allowed a finite number >= 0 (m)");
  hw::ReplayBuilder wide({.entrance_zone_m = 60.0});
  wide.add_step(0, 0.0, vs);
  for (const hw::ReplayEvent& e : wide.events()) CHECK(e.zone == hw::Zone::entrance);
}

TEST_CASE("replay: events behind a further entrance are in its entrance zone",
          "[highway][replay]") {
  // A ramp at x = 130 with the 50 m zone: rear vehicles at 130 and 179.9 are in its zone, at
  // 129.9 and 180 not (each pair 1 m apart, lines 3 m apart).
  const std::vector<hw::ReplayVehicle> vs = {
      rv(1, 184.5, 1.0), rv(2, 180.0, 1.0), rv(3, 184.4, 4.0),  rv(4, 179.9, 4.0),
      rv(5, 134.5, 7.0), rv(6, 130.0, 7.0), rv(7, 134.4, 10.0), rv(8, 129.9, 10.0)};
  hw::ReplayBuilder b({.entrance_x_m = {130.0}});
  b.add_step(0, 0.0, vs);
  REQUIRE(b.events().size() == 4);
  for (const hw::ReplayEvent& e : b.events())
    CHECK(e.zone == (e.rear_id == 4 || e.rear_id == 6 ? hw::Zone::entrance : hw::Zone::road));
  CHECK(b.to_json(json::object())["entrance_x_m"] == json::array({130.0}));
  // Read from a run's summary: config.entrances[].x_m; none before entrances existed.
  const json summary = {
      {"config", {{"entrances", json::array({{{"name", "ramp"}, {"x_m", 130.0}}})}}}};
  CHECK(hw::replay_entrance_x_m(summary, "s.json") == std::vector<double>{130.0});
  CHECK(hw::replay_entrance_x_m(json::object(), "s.json").empty());
  CHECK_THROWS_WITH(
      hw::replay_entrance_x_m(
          {{"config", {{"entrances", json::array({{{"name", "ramp"}, {"x_m", "far"}}})}}}},
          "s.json"),
      "s.json: config.entrances[0].x_m = \"far\": allowed a finite number >= 0 (m)");
  CHECK_THROWS_WITH(hw::replay_entrance_x_m({{"config", {{"entrances", 3}}}}, "s.json"),
                    "s.json: config.entrances = 3: allowed an array of entrances");
}

TEST_CASE("replay: an approach and an overlap are one gap collision and one collision",
          "[highway][replay]") {
  // Vehicle 2 at 30 m/s closes on vehicle 1 at 20 m/s from a 16.5 m bumper gap, drives
  // through it (constant vehicles) and leaves it behind: the gap falls below 2.5 m at 1.5 s,
  // the rectangles overlap from 1.75 s to 2.25 s, the gap is back above 2.5 m at 2.75 s.
  hw::ReplayBuilder b({.every = 1, .gap_threshold_m = 2.5});
  for (std::uint64_t s = 0; s < 16; ++s) {
    const double t = 0.25 * static_cast<double>(s);
    const std::vector<hw::ReplayVehicle> vs = {rv(1, 100 + 20 * t, 5.0), rv(2, 80 + 30 * t, 5.5)};
    b.add_step(s, t, vs);
  }
  using K = hw::ReplayEvent::Kind;
  REQUIRE(b.events().size() == 2);
  CHECK(b.events()[0].kind == K::gap);
  CHECK(b.events()[0].time_s == 1.5);
  CHECK(b.events()[0].rear_id == 2);
  CHECK(b.events()[0].gap_m == Approx(1.5));
  CHECK(b.events()[1].kind == K::collision);
  CHECK(b.events()[1].time_s == 1.75);
  CHECK(b.events()[1].gap_m == Approx(-1.0));
  // Per-vehicle flags of the frames: gap at 1.5, overlap 1.75 .. 2.25, gap at 2.5, then clear.
  const json j = b.to_json(json::object());
  const std::vector<std::uint8_t> flags = unbase64(j["rows"]["flags_u8"].get<std::string>());
  REQUIRE(flags.size() == 32);
  auto at = [&](int step) { return flags[2 * step] | flags[2 * step + 1]; };
  CHECK(at(5) == 0);
  CHECK(at(6) == hw::replay_flag_gap);
  CHECK(at(7) == hw::replay_flag_overlap);
  CHECK(at(9) == hw::replay_flag_overlap);
  CHECK(at(10) == hw::replay_flag_gap);
  CHECK(at(11) == 0);
  CHECK(j["counts"]["collisions"] == 1);
  CHECK(j["counts"]["gap_collisions"] == 1);
}

TEST_CASE("replay: a pair that opens and closes again counts twice - a jump into overlap is both",
          "[highway][replay]") {
  hw::ReplayBuilder b;
  const double gaps[] = {1.0, 3.0, 1.0, -1.0};  // bumper gaps at steps 0..3
  for (std::uint64_t s = 0; s < 4; ++s) {
    const std::vector<hw::ReplayVehicle> vs = {rv(1, 100.0, 5.0), rv(2, 103.5 + gaps[s], 5.0)};
    b.add_step(s, 0.25 * static_cast<double>(s), vs);
  }
  using K = hw::ReplayEvent::Kind;
  REQUIRE(b.events().size() == 3);
  CHECK(b.events()[0].kind == K::gap);
  CHECK(b.events()[0].step == 0);
  CHECK(b.events()[1].kind == K::gap);
  CHECK(b.events()[1].step == 2);
  CHECK(b.events()[2].kind == K::collision);
  CHECK(b.events()[2].step == 3);
  hw::ReplayBuilder jump;  // from far apart straight into overlap: a gap collision and a collision
  for (std::uint64_t s = 0; s < 2; ++s) {
    const std::vector<hw::ReplayVehicle> vs = {rv(1, 100.0, 5.0),
                                               rv(2, s == 0 ? 120.0 : 101.0, 5.0)};
    jump.add_step(s, 0.25 * static_cast<double>(s), vs);
  }
  REQUIRE(jump.events().size() == 2);
  CHECK(jump.events()[0].kind == K::gap);
  CHECK(jump.events()[1].kind == K::collision);
}

TEST_CASE("replay: side by side without lateral overlap is no event - the threshold counts",
          "[highway][replay]") {
  hw::ReplayBuilder side;
  const std::vector<hw::ReplayVehicle> beside = {rv(1, 100.0, 2.0), rv(2, 100.5, 3.6)};
  side.add_step(0, 0.0, beside);  // |dy| = 1.6 = (w + w)/2: touching, not overlapping
  CHECK(side.events().empty());
  const std::vector<hw::ReplayVehicle> close = {rv(1, 100.0, 5.0), rv(2, 105.5, 5.0)};  // gap 2
  hw::ReplayBuilder strict({.every = 1, .gap_threshold_m = 2.0});
  strict.add_step(0, 0.0, close);
  CHECK(strict.events().empty());  // gap 2 is not below 2
  hw::ReplayBuilder wide({.every = 1, .gap_threshold_m = 2.01});
  wide.add_step(0, 0.0, close);
  CHECK(wide.events().size() == 1);
}

TEST_CASE("replay: every K-th step is kept, and every step with an event", "[highway][replay]") {
  hw::ReplayBuilder b({.every = 4, .gap_threshold_m = 2.5});
  for (std::uint64_t s = 0; s < 10; ++s) {
    std::vector<hw::ReplayVehicle> vs = {rv(7, 10.0 * static_cast<double>(s), 5.0)};
    if (s == 5) vs.push_back(rv(8, 10.0 * static_cast<double>(s) + 4.0, 5.0));  // gap 0.5 m
    b.add_step(s, 0.25 * static_cast<double>(s), vs);
  }
  CHECK(b.frames() == 4);  // steps 0, 4, 5, 8
  CHECK(b.rows() == 5);
  CHECK(b.vehicles() == 2);
  const json j = b.to_json(json::object());
  CHECK(u32(j["frames"]["step_u32"]) == std::vector<std::uint32_t>{0, 4, 5, 8});
  CHECK(u32(j["frames"]["start_u32"]) == std::vector<std::uint32_t>{0, 1, 2, 4});
  CHECK(u32(j["vehicles"]["id_u32"]) == std::vector<std::uint32_t>{7, 8});
  const std::vector<double> x = channel(j["rows"]["x"]);
  REQUIRE(x.size() == 5);
  CHECK(x[3] == 54.0);
  CHECK(x[4] == 80.0);
  CHECK_THROWS_AS(b.add_step(9, 2.25, {}), std::logic_error);  // steps must increase
}

TEST_CASE("replay: the gap threshold comes from config.metrics.collision_gap_m",
          "[highway][replay]") {
  CHECK(hw::replay_gap_threshold_m(json::object(), "s") == 2.5);
  CHECK(hw::replay_gap_threshold_m(json{{"config", {{"road", json::object()}}}}, "s") == 2.5);
  CHECK(hw::replay_gap_threshold_m(json{{"config", {{"metrics", {{"collision_gap_m", 1.0}}}}}},
                                   "s") == 1.0);
  CHECK_THROWS_WITH(
      hw::replay_gap_threshold_m(json{{"config", {{"metrics", {{"collision_gap_m", -1}}}}}}, "s"),
      Catch::Contains("config.metrics.collision_gap_m = -1"));
}

TEST_CASE("replay: recorded from the simulator, its collisions are the run's",
          "[highway][replay]") {
  hw::HighwayConfig c;
  c.simulation.duration_s = 4.0;
  c.simulation.demand.flow_veh_per_h = 0.0;
  c.simulation.vehicles = {{vehicle(1, 100.0, 5.0, 20.0, 20.0), hw::Controller::constant},
                           {vehicle(2, 80.0, 5.5, 30.0, 30.0), hw::Controller::constant}};
  hw::Simulator sim(c.simulation, maker<KeepVelocity>());
  hw::ReplayRecorder rec(c, 1);
  sim.add_observer(&rec);
  sim.run();
  CHECK(sim.metrics().collisions == 1);
  CHECK(sim.metrics().safety.gap_collisions == 1);
  const auto& ev = rec.builder().events();
  REQUIRE(ev.size() == 2);
  CHECK(ev[0].kind == hw::ReplayEvent::Kind::gap);
  CHECK(ev[1].kind == hw::ReplayEvent::Kind::collision);
  CHECK(ev[1].step == 7);
  CHECK(rec.builder().frames() == 16);
}

TEST_CASE("replay: the HTML file is self-contained and holds the data", "[highway][replay]") {
  const fs::path d = fresh_dir("html");
  hw::ReplayBuilder b;
  const std::vector<hw::ReplayVehicle> vs = {rv(1, 10.0, 5.0)};
  b.add_step(0, 0.0, vs);
  const json summary = {{"planner", "x</script><script>alert(1)</script>"}};
  const std::uintmax_t bytes = hw::write_replay_html(d / "r.html", {b.to_json(summary)});
  std::ifstream in(d / "r.html");
  std::ostringstream s;
  s << in.rdbuf();
  const std::string html = s.str();
  CHECK(bytes == html.size());
  CHECK(html.rfind("<!DOCTYPE html>", 0) == 0);
  CHECK(html.find("</html>") != std::string::npos);
  // No external resource: nothing is loaded from anywhere.
  for (const char* ref : {"src=", "href=", "http://", "https://", "@import", "url("})
    CHECK(html.find(ref) == std::string::npos);
  // The data parses back, and text in it cannot close the script element.
  const std::string open = "<script type=\"application/json\" id=\"lfmcts-replay-data\">";
  const auto a = html.find(open) + open.size();
  const auto e = html.find("</script>", a);
  const json data = json::parse(html.substr(a, e - a));
  CHECK(data["format"] == "lfmcts-replay");
  CHECK(data["runs"][0]["summary"]["planner"] == summary["planner"]);
  CHECK(data["action_names"].size() == lf::action_count);
  CHECK(fs::directory_iterator(d) != fs::directory_iterator());
  for (const auto& entry : fs::directory_iterator(d))
    CHECK(entry.path().filename() == "r.html");  // no temporary left
}
