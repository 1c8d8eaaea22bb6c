"""lfmcts.run and lfmcts.config_keys: the highway binary's run and validation, in memory."""

import json

import pytest

import lfmcts

# A short run: 10 s of MCTS (nudging) at 50 iterations, no streamed output.
CONFIG = {
    "simulation": {"duration_s": 10, "seed": 11},
    "planner": {"kind": "mcts-nudging", "iterations": 50},
    "output": {"trajectories": False, "fcd": False},
}

# What depends on the machine, not the run.
TIME_FIELDS = {
    "wall_time_s",
    "realtime_factor",
    "mean_decision_us",
    "p99_decision_us",
    "decision_timing",
}


def without_time(summary):
    return {k: v for k, v in summary.items() if k not in TIME_FIELDS}


def test_run_returns_the_summary_of_a_run_that_planned():
    summary = lfmcts.run(CONFIG)
    assert summary["decisions"] > 0
    assert summary["complete"] is True
    assert summary["simulated_time_s"] == pytest.approx(10.0)
    assert summary["planner"] == "mcts-nudging"
    assert summary["config"]["simulation"]["seed"] == 11


def test_run_equals_the_binarys_summary_json_apart_from_time(highway, config_file, tmp_path):
    out = tmp_path / "out"
    done = highway("--config", config_file(CONFIG), "--out", str(out))
    assert done.returncode == 0, done.stderr
    binary = json.loads((out / "summary.json").read_text())
    assert without_time(lfmcts.run(CONFIG)) == without_time(binary)


def test_run_with_out_dir_writes_the_binarys_files(tmp_path):
    summary = lfmcts.run(CONFIG, out_dir=str(tmp_path))
    written = json.loads((tmp_path / "summary.json").read_text())
    assert without_time(written) == without_time(summary)
    assert (tmp_path / "trips.csv").exists()
    assert not (tmp_path / "trajectories.csv").exists()


def test_none_is_the_empty_config():
    # (A default run is 120 s at 1000 iterations: the Planner shows the same resolution.)
    assert lfmcts.Planner(None).config == lfmcts.Planner({}).config


BAD_CONFIGS = {
    "unknown key": ({"planner": {"bogus": 1}}, "planner.bogus"),
    "unknown section": ({"roads": {}}, "roads"),
    "wrong type": ({"simulation": {"duration_s": "long"}}, "simulation.duration_s"),
    "out of range": ({"planner": {"uct_c": -1}}, "planner.uct_c"),
    "unknown planner": ({"planner": {"kind": "greedy"}}, "planner.kind"),
}


@pytest.mark.parametrize("case", sorted(BAD_CONFIGS))
def test_a_bad_config_raises_value_error_naming_the_key(case):
    config, key = BAD_CONFIGS[case]
    with pytest.raises(ValueError) as error:
        lfmcts.run(config)
    assert key in str(error.value)


@pytest.mark.parametrize("case", sorted(BAD_CONFIGS))
def test_a_bad_config_raises_the_binarys_message(case, highway, config_file):
    config, _ = BAD_CONFIGS[case]
    done = highway("--config", config_file(config))
    assert done.returncode == 2
    with pytest.raises(ValueError) as error:
        lfmcts.run(config)
    assert done.stderr == f"highway: {error.value}\n"


def test_a_config_that_is_not_a_dict_is_a_type_error():
    with pytest.raises(TypeError, match="dict"):
        lfmcts.run([("planner", {})])


def test_config_keys_lists_every_section():
    keys = lfmcts.config_keys()
    assert "planner.iterations" in keys and "simulation.seed" in keys
    assert {k.split(".")[0] for k in keys} == {
        "road",
        "simulation",
        "demand",
        "planner",
        "reward",
        "metrics",
        "output",
        "vehicles[]",
        "entrances[]",
    }
