"""PPO (stable-baselines3) on BECCA's mural, through Gymnasium; docs/ecosystem.md shows this file.

Needs the ``ppo`` extra (``pip install -e ".[ppo]"``: stable-baselines3 and torch).
Run: ``python examples/sb3_mural.py [--steps 2048]``.
"""

import argparse

import gymnasium
import numpy as np
from stable_baselines3 import PPO

import worlds  # noqa: F401  registers becca/<world>-v0 with Gymnasium

parser = argparse.ArgumentParser(description=__doc__)
parser.add_argument("--steps", type=int, default=2048, help="PPO training steps")
args = parser.parse_args()

env = gymnasium.make("becca/mural-v0")  # Box(0, 1, (50,)) views, Discrete(9) actions
model = PPO("MlpPolicy", env, n_steps=512, seed=0, verbose=0)
model.learn(total_timesteps=args.steps)

observation, _ = env.reset(seed=1)
rewards = []
for _ in range(500):
    action, _ = model.predict(observation, deterministic=True)
    observation, reward, terminated, truncated, _ = env.step(action)
    rewards.append(reward)
env.close()
print(f"PPO after {args.steps} steps: mean reward {np.mean(rewards):+.3f} over 500 steps")
