"""lfmcts.HighwayParallelEnv and lfmcts.HighwayEnv: the simulator step by step from Python."""

import csv
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import lfmcts

# 30 s at 9400 veh/h, MCTS (nudging) at 20 iterations: a busy road that plans quickly.
CONFIG = {
    "simulation": {"duration_s": 30, "seed": 7},
    "planner": {"kind": "mcts-nudging", "iterations": 20},
}
DT = 0.25  # simulation.time_step_s's default
NEUTRAL = 7  # {0, 0} m/s^2


def action_index(ax, ay):
    """Index of (ax, ay) in lfmcts' action table: 3 ix + iy (actions.hpp)."""
    return 3 * [-5.0, -2.0, 0.0, 2.0, 5.0].index(ax) + [-1.0, 0.0, 1.0].index(ay)


def sampled_episode(seed, steps=200, env=None):
    """Observations and rewards of an episode with sampled actions for every other agent."""
    env = env or lfmcts.HighwayParallelEnv(CONFIG)
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=seed)
    trace = [sorted((k, v.tobytes()) for k, v in obs.items())]
    for _ in range(steps):
        if not env.agents:
            break
        actions = {a: int(rng.integers(15)) for a in env.agents[::2]}
        obs, rewards, _, _, _ = env.step(actions)
        trace.append(sorted((k, v.tobytes(), rewards[k]) for k, v in obs.items()))
    return trace


def test_reset_and_step_round_trip_shapes_dtypes_and_keys():
    env = lfmcts.HighwayParallelEnv(CONFIG)
    assert env.agents == []
    obs, infos = env.reset(seed=1)
    assert set(obs) == set(infos) == set(env.agents)
    space = env.observation_space(env.agents[0])
    assert space.shape == (lfmcts.feature_count,) == (62,)
    assert env.action_space(env.agents[0]).n == 15
    for _ in range(40):
        before = set(env.agents)
        actions = {a: env.action_space(a).sample() for a in env.agents}
        obs, rewards, terminations, truncations, infos = env.step(actions)
        keys = before | {a for a in env.agents if a not in before}
        for d in (obs, rewards, terminations, truncations, infos):
            assert set(d) == keys  # PettingZoo's rule: every dict covers the live agents
        for a, o in obs.items():
            assert o.shape == (62,) and o.dtype == np.float32
            assert space.contains(o)
            assert isinstance(rewards[a], float) and math.isfinite(rewards[a])
            assert isinstance(terminations[a], bool) and isinstance(truncations[a], bool)
        assert all(infos[a]["action"] == actions[a] for a in before)  # the action it took
        batch = env.observation_array()
        assert batch.shape == (len(env.agents), 62)
        assert [f"veh_{i}" for i in env.agent_ids()] == env.agents
        for k, a in enumerate(env.agents):
            np.testing.assert_array_equal(batch[k], obs[a])


def test_the_same_seed_gives_the_same_episode_and_reset_without_one_the_next():
    first = sampled_episode(seed=5)
    assert len(first) == 121  # 30 s: 120 steps after the reset
    env = lfmcts.HighwayParallelEnv(CONFIG)
    assert sampled_episode(5, env=env) == first
    assert sampled_episode(None, env=env) != first  # the next episode: another seed
    assert sampled_episode(5, env=env) == first  # seeding again repeats it
    assert sampled_episode(6) != first
    # Without a seed, the sequence restarts from the configuration's: two fresh environments
    # give the same first and second episodes.
    one, two = lfmcts.HighwayParallelEnv(CONFIG), lfmcts.HighwayParallelEnv(CONFIG)
    assert sampled_episode(None, 30, one) == sampled_episode(None, 30, two)
    assert sampled_episode(None, 30, one) == sampled_episode(None, 30, two)
    assert sampled_episode(None, 30, lfmcts.HighwayParallelEnv(CONFIG)) == sampled_episode(7, 30)


def test_agents_appear_and_leave_and_never_come_back():
    env = lfmcts.HighwayParallelEnv(CONFIG)
    env.reset(seed=2)
    seen, ended, exited = set(env.agents), set(), 0
    while env.agents:
        live = set(env.agents)
        _, _, terminations, truncations, infos = env.step({a: NEUTRAL for a in env.agents})
        for a in live:
            if terminations[a] or truncations[a]:
                assert a not in env.agents
                ended.add(a)
                exited += infos[a].get("end") == "exited"
        assert not (set(env.agents) & ended)
        seen |= set(env.agents)
    assert len(seen) > 60  # 9400 veh/h for 30 s: about 78 entered
    assert ended == seen  # everyone ended: terminated at the road's end, or truncated at 30 s
    summary = env.summary()
    assert exited == summary["vehicles_exited"] > 10
    assert len(seen) == summary["vehicles_entered"]
    with pytest.raises(RuntimeError, match="the run is over"):
        env.step({})


def test_a_python_policy_that_always_brakes_brakes_its_vehicle():
    brake = action_index(-5.0, 0.0)
    env = lfmcts.HighwayParallelEnv(CONFIG)
    env.reset(seed=3)
    for _ in range(40):  # a road with traffic
        env.step({})
    me = env.agents[len(env.agents) // 2]
    speeds = []
    for _ in range(6):
        _, _, terminations, _, infos = env.step({me: brake})
        assert not terminations[me]
        assert infos[me]["action"] == brake
        state = env.state()
        row = state[state[:, 0] == int(me[4:])][0]
        speeds.append(row[3])
    # -5 m/s^2 for 0.25 s a step: 1.25 m/s less each step, down to a stop.
    expected = [max(0.0, speeds[0] - 1.25 * k) for k in range(6)]
    np.testing.assert_allclose(speeds, expected, atol=1e-9)
    assert speeds[-1] < speeds[0] - 5.0


def test_planner_driven_agents_follow_the_binarys_trajectories(highway, config_file, tmp_path):
    config = dict(CONFIG, simulation={"duration_s": 10, "seed": 9})
    out = tmp_path / "out"
    done = highway("--config", config_file(config), "--out", str(out))
    assert done.returncode == 0, done.stderr
    rows = {}
    with open(out / "trajectories.csv") as f:
        for r in csv.DictReader(f):
            values = [float(r[k]) for k in ("x_m", "y_m", "vx_mps", "vy_mps")]
            rows.setdefault(int(r["step"]), {})[int(r["id"])] = (values, int(r["action"]))
    env = lfmcts.HighwayParallelEnv(config)
    env.reset(seed=9)
    step = 0
    while env.agents:
        state = env.state()  # at the start of the step: what the binary writes for it
        binary = rows[step]
        assert sorted(binary) == sorted(int(i) for i in state[:, 0])
        for row in state:
            # The CSV has 4 decimals (writers.hpp): equal to within its rounding (ties included).
            np.testing.assert_allclose(binary[int(row[0])][0], row[1:5], rtol=0, atol=0.5e-4 + 1e-9)
        infos = env.step({})[4]
        for name, info in infos.items():
            if int(name[4:]) in binary:  # acted in the step: the planner's choice, the binary's
                assert info["action"] == binary[int(name[4:])][1]
        step += 1
    assert step == 40


def test_the_planner_module_agrees_with_the_simulators_decision():
    env = lfmcts.HighwayParallelEnv(CONFIG)
    planner = lfmcts.Planner(CONFIG)
    _, infos = env.reset(seed=4, options={"neighbours": True})
    for _ in range(40):
        _, _, _, _, infos = env.step({})
    step = round(env.time_s / DT)
    checked = 0
    scenes = {a: (infos[a]["ego"], infos[a]["neighbours"]) for a in env.agents}
    _, _, _, _, after = env.step({})
    for a, (ego, neighbours) in scenes.items():
        seed = lfmcts.derive_seed(4, [int(a[4:]), step])  # the run's seed, the id, the step
        d = planner.decide(ego, neighbours, seed=seed)
        assert d["action"] == after[a]["action"], a
        checked += 1
    assert checked > 25


def test_highway_env_single_agent():
    env = lfmcts.HighwayEnv(CONFIG)
    assert env.action_space.n == 15
    assert env.observation_space.shape == (62,)
    obs, info = env.reset(seed=1, options={"warmup_s": 10, "x_m": 120, "vx_mps": 20})
    assert obs.shape == (62,) and obs.dtype == np.float32
    ego = int(env.ego[4:])
    state = env.state()
    row = state[state[:, 0] == ego][0]
    assert row[1] == 120.0 and row[3] == 20.0
    total, steps = 0.0, 0
    while True:
        obs, reward, terminated, truncated, info = env.step(NEUTRAL)
        total += reward
        steps += 1
        if terminated or truncated:
            break
    assert terminated and info["end"] == "exited"
    assert steps == math.ceil((500 - 120) / (20 * DT))  # constant speed to x = 500
    with pytest.raises(RuntimeError, match="episode is over"):
        env.step(NEUTRAL)
    first = env.reset(seed=3)[0]
    assert np.array_equal(env.reset(seed=3)[0], first)


def test_observations_hold_the_boundary_inputs_when_asked():
    # The narrowing of examples/scenarios/narrowing.json: the left boundary closes from
    # 10.2 m to 6.8 m between x = 200 and 250 m.
    road = {"length_m": 500, "profile": [
        {"x_m": 0, "right_m": 0, "left_m": 10.2}, {"x_m": 200, "right_m": 0, "left_m": 10.2},
        {"x_m": 250, "right_m": 0, "left_m": 6.8}]}
    config = dict(CONFIG, road=road, output={"features": "boundaries"})
    env = lfmcts.HighwayParallelEnv(config)
    obs, _ = env.reset(seed=2)
    assert env.observation_space(env.agents[0]).shape == (68,)
    for _ in range(40):
        obs, *_ = env.step({})
    rows = env.observation_array()
    assert rows.shape == (len(env.agents), 68)
    state = env.state()  # [id, px, py, ...] of every vehicle, in the order of the agents
    assert [f"veh_{int(i)}" for i in state[:, 0]] == env.agents
    x = state[:, 1]
    before, beyond = x < 150, x > 250  # 50 m or more before the taper; past its end
    assert before.any() and beyond.any()
    # Features 62 .. 67: py - right and left - py at the ego, 25 m and 50 m ahead.
    np.testing.assert_allclose(rows[:, 62], rows[:, 0], atol=1e-5)
    np.testing.assert_allclose(rows[before, 63], 10.2 - rows[before, 0], atol=1e-5)
    np.testing.assert_allclose(rows[before, 67], 10.2 - rows[before, 0], atol=1e-5)
    np.testing.assert_allclose(rows[beyond, 63], 6.8 - rows[beyond, 0], atol=1e-5)
    # A planner without a model observes the paper's 62 by default.
    assert lfmcts.HighwayEnv(CONFIG).observation_space.shape == (62,)
    with pytest.raises(Exception, match="output.features"):
        lfmcts.HighwayParallelEnv(dict(CONFIG, output={"features": "lanes"}))


def test_bad_configurations_and_arguments_raise(highway, config_file):
    bad = {"planner": {"kind": "mcts-nudging", "iterations": -1}}
    done = highway("--config", config_file(bad))
    assert done.returncode == 2
    for make in (lfmcts.HighwayParallelEnv, lfmcts.HighwayEnv):
        with pytest.raises(ValueError) as error:
            make(bad)
        assert done.stderr == f"highway: {error.value}\n"
    with pytest.raises(ValueError, match="unknown key"):
        lfmcts.HighwayParallelEnv({"simulation": {"durations": 3}})
    env = lfmcts.HighwayParallelEnv(CONFIG)
    with pytest.raises(RuntimeError, match="call reset"):
        env.step({})
    env.reset(seed=1)
    with pytest.raises(ValueError, match="is not an agent of this step"):
        env.step({"veh_99999": NEUTRAL})
    with pytest.raises(ValueError, match="allowed 0 .. 14"):
        env.step({env.agents[0]: 15})
    with pytest.raises(TypeError, match="expected an int"):
        env.step({env.agents[0]: "brake"})
    with pytest.raises(ValueError, match="unknown key 'neighbors'"):
        env.reset(options={"neighbors": True})
    single = lfmcts.HighwayEnv(CONFIG)
    with pytest.raises(ValueError, match="warmup_s = 50.0"):
        single.reset(options={"warmup_s": 50})
    with pytest.raises(ValueError, match="py_m = 0.1"):
        single.reset(options={"y_m": 0.1, "warmup_s": 1})


EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "python"


@pytest.mark.parametrize("script", ["random_agents.py", "policy_for_some.py"])
def test_the_examples_run(script):
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / script)], capture_output=True, text=True, env=os.environ
    )
    assert done.returncode == 0, done.stderr
    assert "collisions" in done.stdout


def test_with_out_dir_each_episode_writes_the_binarys_files(highway, config_file, tmp_path):
    config = dict(CONFIG, simulation={"duration_s": 10, "seed": 9})
    done = highway("--config", config_file(config), "--out", str(tmp_path / "binary"))
    assert done.returncode == 0, done.stderr
    env = lfmcts.HighwayParallelEnv(config, out_dir=tmp_path / "env")
    env.reset(seed=9)
    while env.agents:
        env.step({})
    first = tmp_path / "env" / "episode_0"
    for name in ("trajectories.csv", "fcd.xml", "trips.csv"):
        assert (first / name).read_bytes() == (tmp_path / "binary" / name).read_bytes(), name
    assert json.loads((first / "summary.json").read_text())["complete"] is True
    env.reset(seed=3)  # episode 1, cut short by close()
    env.step({})
    env.close()
    cut = json.loads((tmp_path / "env" / "episode_1" / "summary.json").read_text())
    assert cut["complete"] is False and "closed before the run's end" in cut["reason"]
    assert not (tmp_path / "env" / "episode_1" / "trajectories.csv").exists()
    assert env.agents == []
    with pytest.raises(RuntimeError, match="call reset"):
        env.step({})
    with pytest.raises(ValueError, match="output.dataset = true needs out_dir"):
        lfmcts.HighwayParallelEnv(dict(config, output={"dataset": True}))
