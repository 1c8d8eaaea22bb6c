"""lfmcts: lane-free MCTS and the open-highway simulator, from Python (docs/python.md).

The compiled part is lfmcts._lfmcts (python/module.cpp); the spaces are pure Python
(lfmcts.spaces), or gymnasium.spaces where gymnasium is importable.
"""

from ._lfmcts import (
    DatasetError,
    Planner,
    __version__,
    action_count,
    config_keys,
    feature_count,
    load_dataset,
    run,
)
from .spaces import Box, Discrete

__all__ = [
    "Box",
    "DatasetError",
    "Discrete",
    "Planner",
    "__version__",
    "action_count",
    "config_keys",
    "feature_count",
    "load_dataset",
    "run",
]
