// SUMO's collision output (plain text, no SUMO needed): a pair counts at its onset, once per
// run of consecutive steps that list it, in either order; unknown ids are skipped.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <lfmcts/sumo/collision_output.hpp>
#include <string>
#include <unordered_map>

namespace fs = std::filesystem;
namespace ls = lfmcts::sumo;

namespace {

// One file per test case and process: ctest runs each test case as a process of its own.
fs::path write_output(const std::string& name, const std::string& records) {
  const fs::path dir =
      fs::temp_directory_path() / ("lfmcts_sumo_collision_output_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const fs::path path = dir / name;
  std::ofstream out(path);
  out << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\n"
         "<collisions xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\">\n"
      << records << "</collisions>\n";
  return path;
}

std::string record(const char* time, const char* collider, const char* victim) {
  return std::string("    <collision time=\"") + time +
         "\" type=\"collision\" lane=\"highway_0\" pos=\"81.09\" collider=\"" + collider +
         "\" victim=\"" + victim + "\" colliderType=\"lfmcts\" victimType=\"lfmcts\"/>\n";
}

const std::unordered_map<std::string, std::uint32_t> ids = {{"a", 1}, {"b", 2}, {"c", 3}};

}  // namespace

TEST_CASE("collision output: a pair listed on consecutive steps counts once, in either order",
          "[sumo]") {
  const fs::path path =
      write_output("consecutive.xml",
                   record("8.75", "a", "b") + record("9.00", "b", "a") + record("9.25", "a", "b"));
  CHECK(ls::count_collision_onsets(path, ids, 0.25) == 1);
  fs::remove_all(path.parent_path());
}

TEST_CASE("collision output: a pair listed again after a gap counts twice", "[sumo]") {
  const fs::path path = write_output(
      "gap.xml", record("8.75", "a", "b") + record("9.00", "a", "b") + record("9.50", "a", "b"));
  CHECK(ls::count_collision_onsets(path, ids, 0.25) == 2);
  // Two pairs at one step are two onsets; a pair listed twice at one step (each vehicle the
  // collider once) is one.
  const fs::path two =
      write_output("two.xml", record("1.00", "a", "b") + record("1.00", "b", "a") +
                                  record("1.00", "a", "c") + record("1.25", "a", "c"));
  CHECK(ls::count_collision_onsets(two, ids, 0.25) == 2);
  fs::remove_all(path.parent_path());
}

TEST_CASE("collision output: records naming an unknown id are skipped", "[sumo]") {
  const fs::path path =
      write_output("unknown.xml", record("2.00", "a", "person0") + record("2.25", "x", "b") +
                                      record("2.50", "b", "c"));
  CHECK(ls::count_collision_onsets(path, ids, 0.25) == 1);
  const fs::path none = write_output("none.xml", "");
  CHECK(ls::count_collision_onsets(none, ids, 0.25) == 0);
  fs::remove_all(path.parent_path());
}

TEST_CASE("collision output: an unreadable record or a missing file throws, naming the file",
          "[sumo]") {
  const fs::path path = write_output(
      "unreadable.xml", record("2.00", "a", "b") + "    <collision time=\"2.25\" victim=\"b\"/>\n");
  CHECK_THROWS_AS(ls::count_collision_onsets(path, ids, 0.25), ls::SumoFailure);
  CHECK_THROWS_WITH(
      ls::count_collision_onsets(path, ids, 0.25),
      Catch::Contains("unreadable line in SUMO's collision output " + path.string()) &&
          Catch::Contains("<collision time=\"2.25\" victim=\"b\"/>"));
  const fs::path missing = path.parent_path() / "missing.xml";
  CHECK_THROWS_WITH(ls::count_collision_onsets(missing, ids, 0.25),
                    Catch::Equals("SUMO wrote no collision output " + missing.string()));
  fs::remove_all(path.parent_path());
}
