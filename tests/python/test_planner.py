"""lfmcts.Planner: one decision of the configured planner kind for a scene of numpy arrays."""

import numpy as np
import pytest

import lfmcts

MCTS = {"planner": {"kind": "mcts-nudging", "iterations": 300}}

# Rows: px, py, vx, vy, desired_speed, length, width (m, m/s).
EGO = np.array([100.0, 5.0, 10.0, 0.0, 30.0, 3.5, 1.6])
STOPPED_AHEAD = np.array([[110.0, 5.0, 0.0, 0.0, 30.0, 3.5, 1.6]])
TRAFFIC = np.array(
    [
        [130.0, 3.0, 24.0, 0.0, 28.0, 3.5, 1.6],
        [80.0, 7.0, 27.0, 0.2, 31.0, 4.0, 1.8],
        [115.0, 8.5, 25.0, -0.1, 30.0, 3.5, 1.6],
    ]
)


def test_same_seed_same_decision():
    planner = lfmcts.Planner(MCTS)
    first = planner.decide(EGO, TRAFFIC, seed=42)
    planner.decide(EGO, STOPPED_AHEAD, seed=1)  # nothing carries over between calls
    assert planner.decide(EGO, TRAFFIC, seed=42) == first
    assert lfmcts.Planner(MCTS).decide(EGO, TRAFFIC, seed=42) == first


def test_the_decision_reports_the_roots_children():
    d = lfmcts.Planner(MCTS).decide(EGO, TRAFFIC, seed=3)
    assert 0 <= d["action"] < lfmcts.action_count
    children = d["children"]
    assert [c["action"] for c in children] == list(range(lfmcts.action_count))
    assert sum(c["visits"] for c in children) > 0
    assert max(children, key=lambda c: (c["visits"], c["q"]))["action"] == d["action"]
    assert sum(c["prior"] for c in children) == pytest.approx(1.0, abs=1e-5)


def test_a_stopped_car_ahead_makes_the_planner_brake_or_move_aside():
    d = lfmcts.Planner(MCTS).decide(EGO, STOPPED_AHEAD, seed=1)
    assert d["ax_mps2"] < 0 or abs(d["ay_mps2"]) > 0


def test_an_empty_road_takes_no_others():
    d = lfmcts.Planner(MCTS).decide(EGO, seed=1)
    assert d["action"] >= 0
    assert lfmcts.Planner(MCTS).decide(EGO, np.zeros((0, 7)), seed=1) == d


def test_the_network_kinds_use_the_shipped_model():
    nn = lfmcts.Planner({"planner": {"kind": "nn"}}).decide(EGO, TRAFFIC)
    assert nn["children"] == [] and 0 <= nn["action"] < lfmcts.action_count
    guided = lfmcts.Planner({"planner": {"kind": "nn-mcts", "iterations": 50}}).decide(EGO, TRAFFIC)
    priors = [c["prior"] for c in guided["children"]]
    assert sum(priors) == pytest.approx(1.0, abs=1e-5) and max(priors) > min(priors)


def test_bad_scenes_and_configs_raise_value_error():
    planner = lfmcts.Planner(MCTS)
    with pytest.raises(ValueError, match="ego"):
        planner.decide(EGO[:6])
    with pytest.raises(ValueError, match="others"):
        planner.decide(EGO, np.zeros((2, 6)))
    with pytest.raises(ValueError, match=r"others\[0\]: length"):
        planner.decide(EGO, np.array([[110.0, 5.0, 0.0, 0.0, 30.0, 0.0, 1.6]]))
    with pytest.raises(ValueError, match="planner.iterationz"):
        lfmcts.Planner({"planner": {"iterationz": 5}})
    with pytest.raises(ValueError, match="planner.model"):
        lfmcts.Planner({"planner": {"kind": "nn", "model": "/nonexistent.json"}})
