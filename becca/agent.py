"""Placeholder: being written (the real agent lands shortly)."""
import numpy as np
from .config import Config

class Agent:
    def __init__(self, n_observations, n_actions, *, config=None, seed=None):
        self.n_observations, self.n_actions = n_observations, n_actions
        self.config = config or Config()
        self.rng = np.random.default_rng(seed)

    def step(self, observation, reward):
        action = np.zeros(self.n_actions)
        action[self.rng.integers(self.n_actions)] = 1.0
        return action
