"""A Python policy in charge of some vehicles, the planner of the rest (docs/python.md).

The policy here is a linear softmax over the 62 features in numpy, standing in for a PyTorch
or JAX network: replace `policy` with e.g.
    logits = model(torch.from_numpy(obs)); actions = logits.argmax(-1).numpy()
"""
import numpy as np

import lfmcts

config = {"simulation": {"duration_s": 30, "seed": 1},
          "planner": {"kind": "mcts-nudging", "iterations": 30}}
env = lfmcts.HighwayParallelEnv(config)
rng = np.random.default_rng(0)
weights = rng.normal(scale=0.01, size=(lfmcts.feature_count, lfmcts.action_count))


def policy(obs):
    """One action per row of an (n, 62) float32 batch."""
    logits = obs @ weights
    return logits.argmax(axis=1)


env.reset(seed=1)
mine_total = 0.0
while env.agents:
    ids = env.agent_ids()         # aligned with env.agents and observation_array()
    mine = ids % 2 == 0           # this policy drives the even ids; the planner the others
    obs = env.observation_array()  # (n, 62), one forward pass for all of them
    chosen = policy(obs[mine])
    actions = dict(zip(np.array(env.agents)[mine], chosen.tolist()))
    _, rewards, _, _, _ = env.step(actions)
    mine_total += sum(r for a, r in rewards.items() if int(a[4:]) % 2 == 0)
print(f"return of the policy's vehicles: {mine_total:.1f}; "
      f"collisions on the road: {env.summary()['collisions']}")
