"""Every vehicle of the open highway driven by random actions from Python (docs/python.md)."""
import numpy as np

import lfmcts

env = lfmcts.HighwayParallelEnv({"simulation": {"duration_s": 60},
                                 "demand": {"flow_veh_per_h": 9400}})
rng = np.random.default_rng(0)
for episode in range(3):
    observations, infos = env.reset(seed=episode)
    returns = {}
    while env.agents:  # empty once the run's 60 s are over
        actions = {agent: int(rng.integers(15)) for agent in env.agents}
        observations, rewards, terminations, truncations, infos = env.step(actions)
        for agent, reward in rewards.items():
            returns[agent] = returns.get(agent, 0.0) + reward
        # An agent that ended (terminated or truncated) is not in env.agents any more.
    summary = env.summary()
    print(f"episode {episode}: {len(returns)} vehicles, mean return "
          f"{np.mean(list(returns.values())):.2f}, {summary['collisions']} collisions")
