"""lfmcts.load_dataset: a dataset written by highway --record, as numpy arrays."""

import gc

import numpy as np
import pytest

import lfmcts

CONFIG = {
    "simulation": {"duration_s": 3, "seed": 5},
    "planner": {"kind": "mcts-nudging", "iterations": 20},
    "output": {"trajectories": False, "fcd": False},
}


def read_text(path):
    """The records of a dataset file, read without lfmcts: (features, actions, visits, rest)."""
    lines = [l for l in open(path).read().splitlines() if not l.startswith("#")]
    rows = np.array([[float(v) for v in l.split(",")] for l in lines[1:]], dtype=np.float64)
    f, a = lfmcts.feature_count, lfmcts.action_count
    return rows[:, :f], rows[:, f], rows[:, f + 1 : f + 1 + a], rows[:, f + 1 + a :]


@pytest.mark.parametrize("name", ["d.csv", "d.csv.gz"])
def test_load_dataset_reads_what_highway_recorded(name, highway, config_file, tmp_path):
    path = tmp_path / name
    done = highway("--config", config_file(CONFIG), "--record", str(path))
    if done.returncode == 2 and "zlib" in done.stderr:
        pytest.skip("built without zlib")
    assert done.returncode == 0, done.stderr
    data = lfmcts.load_dataset(str(path))
    n = data["actions"].shape[0]
    assert n > 0 and f"({n} decisions)" in done.stdout
    assert data["features"].shape == (n, 62) and data["features"].dtype == np.float32
    assert data["actions"].shape == (n,) and data["actions"].dtype == np.int32
    assert data["visits"].shape == (n, 15) and data["visits"].dtype == np.float32
    assert np.allclose(data["visits"].sum(axis=1), 1.0, atol=1e-3)
    assert '"mcts-nudging"' in data["config"]
    if name.endswith(".csv"):
        features, actions, visits, rest = read_text(path)
        assert np.array_equal(data["features"], features.astype(np.float32))
        assert np.array_equal(data["actions"], actions.astype(np.int32))
        assert np.array_equal(data["visits"], visits.astype(np.float32))
        assert np.array_equal(data["q"], rest[:, :15].astype(np.float32))
        assert np.array_equal(data["values"], rest[:, 15].astype(np.float32))
    # The arrays share the dataset's memory, kept alive by whichever array is still referenced.
    visits = data["visits"].copy()
    view = data["visits"]
    del data
    gc.collect()
    assert np.array_equal(view, visits)


def test_a_missing_or_bad_file_raises_value_error(tmp_path):
    with pytest.raises(ValueError, match="nonexistent"):
        lfmcts.load_dataset(str(tmp_path / "nonexistent.csv"))
    bad = tmp_path / "bad.csv"
    bad.write_text("not a dataset\n")
    with pytest.raises(ValueError, match="bad.csv"):
        lfmcts.load_dataset(str(bad))
