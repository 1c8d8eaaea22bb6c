#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "helpers.hpp"

using namespace hwtest;
namespace fs = std::filesystem;

TEST_CASE("writers: an uncommitted file leaves nothing behind", "[highway][writers]") {
  const fs::path d = fresh_dir("atomic");
  {
    hw::AtomicFile f(d, "x.csv");
    f.write("partial");
    CHECK(fs::exists(d / ".x.csv.partial"));
    CHECK_FALSE(fs::exists(d / "x.csv"));
  }
  CHECK(fs::is_empty(d));
  {
    hw::AtomicFile f(d, "x.csv");
    f.write("whole\n");
    f.commit();
  }
  CHECK(slurp(d / "x.csv") == "whole\n");
  CHECK_FALSE(fs::exists(d / ".x.csv.partial"));
  fs::remove_all(d);
}

TEST_CASE("writers: a run writes the four files with their headers", "[highway][writers]") {
  const fs::path d = fresh_dir("run");
  hw::HighwayConfig c;
  c.planner.kind = "keep";
  c.simulation.duration_s = 1.0;
  c.simulation.demand.flow_veh_per_h = 0.0;
  c.simulation.vehicles = {{vehicle(40, 10.0, 3.0, 25.0, 29.0), hw::Controller::planner},
                           {vehicle(41, 20.0, 7.0, 30.0, 30.0), hw::Controller::constant}};
  c.simulation.vehicles[1].vehicle.vy_mps = 30.0;  // heading 45 degrees left of the road
  hw::PlannerRegistry r;
  r.add({.name = "keep",
         .description = "",
         .needs_model = false,
         .prepare = {},
         .make = [](const hw::PlannerSettings&) -> std::unique_ptr<hw::AgentPlanner> {
           return std::make_unique<KeepVelocity>();
         }});
  hw::resolve(c, r);
  // Clamped at the left edge after the first step; fine for this test.
  hw::run_highway(c, r, {.out_dir = d, .progress = nullptr});
  const std::string traj = slurp(d / "trajectories.csv");
  CHECK(traj.rfind("time_s,id,x_m,y_m,vx_mps,vy_mps,ax_mps2,ay_mps2,", 0) == 0);
  CHECK(traj.find("\n0.00,41,20.0000,7.0000,30.0000,30.0000,0.00,0.00,0,-1,30.0000\n") !=
        std::string::npos);
  const std::string fcd = slurp(d / "fcd.xml");
  CHECK(fcd.find("<fcd-export") != std::string::npos);
  CHECK(fcd.find("<timestep time=\"0.75\">") != std::string::npos);
  // Vehicle 41 at t = 0: heading 45 deg left of +x is SUMO angle 45; front = centre + 1.75 m.
  CHECK(fcd.find("<vehicle id=\"41\" x=\"21.24\" y=\"8.24\" angle=\"45.00\" type=\"constant\" "
                 "speed=\"42.43\" pos=\"21.75\" lane=\"highway_0\" slope=\"0.00\"/>") !=
        std::string::npos);
  CHECK(fcd.find("<vehicle id=\"40\" x=\"11.75\" y=\"3.00\" angle=\"90.00\" type=\"keep\"") !=
        std::string::npos);
  CHECK(fcd.size() > 14);
  CHECK(fcd.substr(fcd.size() - 14) == "</fcd-export>\n");
  const std::string trips = slurp(d / "trips.csv");
  CHECK(trips.rfind("id,controller,entry_time_s,entry_x_m,exit_time_s,desired_speed_mps,", 0) == 0);
  CHECK(trips.find(",collisions,boundary_events,gap_collisions,ttc_events,min_ttc_s,min_gap_m,"
                   "removed_time_s,entry_speed_mps,entrance_collisions,entrance_gap_collisions,"
                   "entrance_ttc_events,conflict_at_birth,left_time_s\n") != std::string::npos);
  // No leader in lateral overlap ever (41 drives off to the left edge): TTC and gap empty;
  // entered at 25 m/s, nothing in the entrance zone, no conflict at birth, no leave time.
  CHECK(
      trips.find("\n40,planner,0.0000,10.0000,,29.0000,25.0000,,,0,0,0,0,,,,25.0000,0,0,0,0,\n") !=
      std::string::npos);
  const auto summary = nlohmann::json::parse(slurp(d / "summary.json"));
  for (const char* key :
       {"collisions", "boundary_events", "mean_speed_mps", "mean_delay_s", "vehicles_entered",
        "vehicles_exited", "insertion_backlog", "decisions", "mean_decision_us", "p99_decision_us",
        "wall_time_s", "realtime_factor", "config", "version", "vehicles_removed",
        "vehicles_balance", "safety", "trees"})
    CHECK(summary.contains(key));
  for (const char* key :
       {"collisions", "collision_pair_steps", "gap_collisions", "ttc_events", "min_ttc_s", "tet_s",
        "tit_s2", "min_gap_m", "gap_p01_m", "gap_p05_m", "gap_samples"})
    CHECK(summary["safety"].contains(key));
  CHECK(summary["safety"]["min_ttc_s"].is_null());  // no pair ever closed in
  CHECK(summary["vehicles_balance"] == true);
  CHECK(summary["version"] == lfmcts::version_string);
  CHECK(summary["decisions"] == 4);
  // "keep" does not search: no tree, so no tree means.
  CHECK(summary["trees"]["decisions"] == 0);
  CHECK(summary["trees"]["mean_nodes"].is_null());
  CHECK(summary["trees"]["mean_max_depth"].is_null());
  CHECK(summary["trees"]["max_depth"] == 0);
  CHECK(summary["mean_delay_s"].is_null());  // nobody left the road
  CHECK(summary["config"]["planner"]["kind"] == "keep");
  for (const auto& e : fs::directory_iterator(d))
    CHECK(e.path().filename().string().front() != '.');  // no temporary left
  fs::remove_all(d);
}
