"""lfmcts: lane-free MCTS and the open-highway simulator, from Python (docs/python.md).

The compiled part is lfmcts._lfmcts (python/module.cpp, python/env.cpp); the environments'
Python face is lfmcts.env, and the spaces are pure Python (lfmcts.spaces), or gymnasium.spaces
where gymnasium is importable.
"""

from ._lfmcts import (
    DatasetError,
    Planner,
    __version__,
    action_count,
    config_keys,
    derive_seed,
    feature_count,
    load_dataset,
    run,
)
from .env import HighwayEnv, HighwayParallelEnv
from .spaces import Box, Discrete

__all__ = [
    "Box",
    "DatasetError",
    "Discrete",
    "HighwayEnv",
    "HighwayParallelEnv",
    "Planner",
    "__version__",
    "action_count",
    "config_keys",
    "derive_seed",
    "feature_count",
    "load_dataset",
    "run",
]
