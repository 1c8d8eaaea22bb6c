#pragma once
/// @file collision_output.hpp
/// SUMO's collisions of a bridge run (bridge.hpp), read from SUMO's --collision-output:
/// libtraci 1.15 does not implement Simulation::getCollisions() (it always returns an empty
/// list; SUMO issue 12861), and the output holds the same records (one per step and collider).
/// Plain text: no SUMO needed to read it.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "../highway/safety.hpp"
#include "process.hpp"

namespace lfmcts::sumo {

namespace detail {
/// The value of attribute `name` in one line of XML; none when the line has no such attribute.
inline std::optional<std::string> xml_attribute(const std::string& line, const char* name) {
  const std::string key = std::string(" ") + name + "=\"";
  const std::size_t at = line.find(key);
  if (at == std::string::npos) return std::nullopt;
  const std::size_t begin = at + key.size();
  const std::size_t end = line.find('"', begin);
  if (end == std::string::npos) return std::nullopt;
  return line.substr(begin, end - begin);
}
}  // namespace detail

/// The collision onsets in SUMO's collision output `path` (one `<collision .../>` per line, as
/// SUMO writes it), for a run of steps of `step_s`: a pair listed at a step (in either order)
/// that was not listed at the previous step counts once. Vehicles are named by their SUMO ids,
/// `ids` gives their numbers; a record naming an id not in `ids` (e.g. a person) is skipped.
/// Throws SumoFailure when the file cannot be read or a record lacks its time, collider or
/// victim (the message names the file).
inline std::uint64_t count_collision_onsets(
    const std::filesystem::path& path, const std::unordered_map<std::string, std::uint32_t>& ids,
    double step_s) {
  std::ifstream in(path);
  if (!in) throw SumoFailure("SUMO wrote no collision output " + path.string());
  std::map<std::int64_t, std::vector<std::uint64_t>> by_step;
  std::string line;
  while (std::getline(in, line)) {
    if (line.find("<collision ") == std::string::npos) continue;
    const auto time = detail::xml_attribute(line, "time");
    const auto collider = detail::xml_attribute(line, "collider");
    const auto victim = detail::xml_attribute(line, "victim");
    if (!time || !collider || !victim)
      throw SumoFailure("unreadable line in SUMO's collision output " + path.string() + ": " +
                        line);
    const auto a = ids.find(*collider);
    const auto b = ids.find(*victim);
    if (a == ids.end() || b == ids.end()) continue;  // e.g. a person
    by_step[std::llround(std::stod(*time) / step_s)].push_back(
        highway::safety::pair_key(a->second, b->second));
  }
  std::uint64_t onsets = 0;
  std::vector<std::uint64_t> previous;
  std::int64_t previous_step = -2;
  for (auto& [step, keys] : by_step) {
    std::sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
    for (std::uint64_t k : keys) {
      if (step == previous_step + 1 && std::binary_search(previous.begin(), previous.end(), k))
        continue;
      ++onsets;
    }
    previous = keys;
    previous_step = step;
  }
  return onsets;
}

}  // namespace lfmcts::sumo
