"""The open-highway simulator as PettingZoo- and Gymnasium-style environments (docs/python.md).

HighwayParallelEnv follows PettingZoo's Parallel API and HighwayEnv Gymnasium's Env API, by
their documented conventions, without importing either package. Where gymnasium is
importable, the spaces are gymnasium.spaces objects, HighwayEnv is a gymnasium.Env and it is
registered as "lfmcts/Highway-v0" (HighwayParallelEnv as "lfmcts/HighwayParallel-v0" is not a
Gymnasium environment and is not registered).

The simulation, the planners and the building of every step's dicts run in C++
(lfmcts._lfmcts._Environment, python/env.cpp, over include/lfmcts/highway/environment.hpp).
"""

import numpy as np

from . import _lfmcts
from .spaces import Box, Discrete

try:
    import gymnasium as _gymnasium
except ImportError:  # no Gymnasium here: HighwayEnv is a plain class with its API
    _gymnasium = None

OBSERVATION_SIZE = _lfmcts.feature_count  # the paper's 62; an env's own: its observation_space
ACTION_COUNT = _lfmcts.action_count
NEUTRAL_ACTION = 7


def _observation_space(size=OBSERVATION_SIZE):
    # size: the env's feature count, from output.features (by default the model's set: 62, or
    # 68 for a model whose input_features is "boundaries")
    return Box(-np.inf, np.inf, shape=(size,), dtype=np.float32)


def _action_space():
    return Discrete(ACTION_COUNT)


class _Seeds:
    """Gymnasium's seeding rule: reset(seed=s) starts the run with simulation.seed = s (so it
    is the highway binary's run with that seed); reset() without a seed starts the next episode
    of the sequence begun by the last seed given (or by the configuration's seed), with the
    seed derive_seed(s, k) for its k-th episode after that one."""

    def __init__(self, config_seed):
        self._base = int(config_seed)
        self._episode = -1

    def next(self, seed):
        if seed is not None:
            seed = int(seed)
            if seed < 0 or seed >= 2**64:
                raise ValueError(f"seed = {seed}: allowed an integer 0 <= seed < 2**64, or None")
            self._base = seed
            self._episode = 0
        else:
            self._episode += 1
        if self._episode == 0:
            return self._base
        return _lfmcts.derive_seed(self._base, [self._episode])


def _options(options, allowed):
    options = {} if options is None else options
    if not isinstance(options, dict):
        raise TypeError(f"options: expected a dict or None, got {type(options).__name__}")
    unknown = sorted(set(options) - set(allowed))
    if unknown:
        raise ValueError(
            f"options: unknown key {unknown[0]!r}: allowed {', '.join(sorted(allowed))}"
        )
    return options


class HighwayParallelEnv:
    """Every vehicle on the road is an agent, "veh_<id>" (a PettingZoo Parallel environment).

    config: the highway binary's JSON configuration as a dict (docs/highway.md), or None for
    the defaults; a bad key or value raises ValueError with the binary's message.

    out_dir: None (the default) writes no files. A folder: each run (each reset) writes into
    out_dir/episode_<k> (k = 0, 1, ...) what `highway --out` writes, as the configuration's
    output section asks (summary.json, trips.csv, trajectories.csv, fcd.xml, dataset.csv),
    committed when the run ends; a run cut short by the next reset or close() leaves only a
    summary.json with "complete": false.

    Agents appear at the entrance (and scripted vehicles at their appear time) and end when
    they leave the road: at its end, taken off after a collision with simulation.on_collision
    = "remove", or a scripted vehicle at its leave time (terminated); the run's end
    (simulation.duration_s, or a full road with on_full = "stop") truncates the rest. An agent
    that gets no action (absent from the dict, or None) is driven by its own controller: the
    configured planner, or a scripted vehicle's schedule.
    """

    metadata = {"name": "lfmcts_highway_parallel_v0", "render_modes": [], "is_parallelizable": True}

    def __init__(self, config=None, out_dir=None):
        self._core = _lfmcts._Environment(config, None if out_dir is None else str(out_dir))
        self._seeds = _Seeds(self._core.config()["simulation"]["seed"])
        self._observation_space = _observation_space(self._core.feature_count)
        self._action_space = _action_space()
        self._started = False
        self.render_mode = None

    # --- PettingZoo's Parallel API ---------------------------------------------------------

    def reset(self, seed=None, options=None):
        """Starts a run: returns (observations, infos) of the agents at t = 0.

        options: {"neighbours": True} adds to every info the agent's own state ("ego", 7
        values [px, py, vx, vy, desired_speed, length, width]) and its neighbours'
        ("neighbours", an (n, 7) array) at the time it acts."""
        options = _options(options, {"neighbours"})
        self._core.reset(self._seeds.next(seed))
        self._started = True
        return self._core.begin(bool(options.get("neighbours", False)))

    def step(self, actions):
        """actions: {agent: action index 0..14 or None}. Returns (observations, rewards,
        terminations, truncations, infos), each keyed by the agents that acted in the step and
        those that appeared in it (reward 0, not ended)."""
        if not self._started:
            raise RuntimeError("HighwayParallelEnv.step: call reset() first")
        if self._core.done:
            raise RuntimeError(
                "HighwayParallelEnv.step: the run is over (env.agents is empty): call reset()"
            )
        return self._core.step(actions)

    @property
    def agents(self):
        """The agents that act in the next step, in road order (front first)."""
        return self._core.agents if self._started else []

    @property
    def num_agents(self):
        return len(self.agents)

    @property
    def max_num_agents(self):
        """At most simulation.capacity vehicles are on the road at once."""
        return self._core.capacity

    @property
    def possible_agents(self):
        """Unknown ahead: vehicles keep entering an open road. The current agents."""
        return self.agents

    def observation_space(self, agent):
        return self._observation_space

    def action_space(self, agent):
        return self._action_space

    def render(self):
        return None

    def close(self):
        """Ends the current run (its files, with out_dir: incomplete); reset() starts another."""
        self._core.close()
        self._started = False

    def state(self):
        """Every vehicle on the road: an (n, 8) float64 array [id, px, py, vx, vy,
        desired_speed, length, width] (m, m/s), in road order."""
        return self._core.vehicles()

    # --- beyond PettingZoo: batched access -------------------------------------------------

    def observation_array(self):
        """The observations of env.agents as one (n, 62) float32 array, rows aligned with
        env.agents and env.agent_ids()."""
        return self._core.observation_array()

    def agent_ids(self):
        """The vehicle ids of env.agents, as a uint32 array."""
        return self._core.agent_ids()

    @property
    def time_s(self):
        """Simulated time at the start of the next step (s)."""
        return self._core.time_s

    def summary(self):
        """The run's metrics so far, as the highway binary's summary.json has them."""
        return self._core.summary()

    @property
    def config(self):
        """The effective configuration, every key present."""
        return self._core.config()


_GymBase = _gymnasium.Env if _gymnasium is not None else object


class HighwayEnv(_GymBase):
    """One ego vehicle driven by the caller among vehicles driven by the planner (a
    Gymnasium-style environment).

    reset(seed=None, options=None) warms the road up with the planner for options["warmup_s"]
    (60 s by default, or half of simulation.duration_s if that is shorter), then places the ego: at x_m (100 m), y_m (mid-road), vx_mps (the
    demand's departure speed), with desired_speed_mps (the middle of the demand's range);
    vehicles in its way (within clearance_m, 5 m, ahead of or behind it) are taken off the
    road. The episode terminates when the ego leaves the road and is truncated at the run's
    end (simulation.duration_s). out_dir: as HighwayParallelEnv's (the warm-up is part of each
    run's files)."""

    metadata = {"render_modes": []}

    def __init__(self, config=None, out_dir=None):
        self._core = _lfmcts._Environment(config, None if out_dir is None else str(out_dir))
        effective = self._core.config()
        self._seeds = _Seeds(effective["simulation"]["seed"])
        self._road = effective["road"]
        self._demand = effective["demand"]
        self._duration_s = effective["simulation"]["duration_s"]
        self.observation_space = _observation_space(self._core.feature_count)
        self.action_space = _action_space()
        self.render_mode = None
        self._ego = None
        self._over = True

    def reset(self, seed=None, options=None):
        if _gymnasium is not None:
            super().reset(seed=seed)
        options = _options(
            options,
            {"x_m", "y_m", "vx_mps", "desired_speed_mps", "warmup_s", "clearance_m", "neighbours"},
        )
        warmup_s = float(options.get("warmup_s", min(60.0, 0.5 * self._duration_s)))
        if not (0.0 <= warmup_s < self._duration_s):
            raise ValueError(
                f"options warmup_s = {warmup_s}: allowed 0 <= warmup_s < simulation.duration_s "
                f"({self._duration_s} s)"
            )
        low, high = self._demand["desired_speed_range_mps"]
        self._core.reset(self._seeds.next(seed))
        self._core.warm_up(warmup_s)
        ego_id = self._core.place(
            float(options.get("x_m", 100.0)),
            float(options.get("y_m", 0.5 * self._road["width_m"])),
            float(options.get("vx_mps", self._demand["departure_speed_mps"])),
            float(options.get("desired_speed_mps", 0.5 * (low + high))),
            float(self._demand["vehicle_length_m"]),
            float(self._demand["vehicle_width_m"]),
            float(options.get("clearance_m", 5.0)),
        )
        self._ego = f"veh_{ego_id}"
        observations, infos = self._core.begin(bool(options.get("neighbours", False)))
        self._over = False
        return observations[self._ego], infos[self._ego]

    def step(self, action):
        if self._over:
            raise RuntimeError("HighwayEnv.step: the episode is over: call reset()")
        observations, rewards, terminations, truncations, infos = self._core.step(
            {self._ego: action}
        )
        terminated = bool(terminations[self._ego])
        truncated = bool(truncations[self._ego])
        self._over = terminated or truncated
        return (
            observations[self._ego],
            float(rewards[self._ego]),
            terminated,
            truncated,
            infos[self._ego],
        )

    @property
    def ego(self):
        """The ego's agent name, "veh_<id>"."""
        return self._ego

    def state(self):
        """Every vehicle on the road, as HighwayParallelEnv.state()."""
        return self._core.vehicles()

    def render(self):
        return None

    def close(self):
        """Ends the current run (its files, with out_dir: incomplete)."""
        self._core.close()
        self._over = True


if _gymnasium is not None:  # pragma: no cover - not on Debian 12
    try:
        _gymnasium.register(id="lfmcts/Highway-v0", entry_point="lfmcts.env:HighwayEnv")
    except Exception:  # already registered (a second import)
        pass
