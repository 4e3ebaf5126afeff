"""Shared helpers for the tests (a plain module: ``from helpers import ...``)."""

from __future__ import annotations

import numpy as np


def random_one_hot_actions(n_actions: int, steps: int, seed: int) -> np.ndarray:
    """``steps`` one-hot actions of length ``n_actions``, each drawn uniformly from ``seed``'s generator."""
    rng = np.random.default_rng(seed)
    return np.eye(n_actions)[rng.integers(n_actions, size=steps)]


def rollout(world, actions, seed):
    """Reset ``world`` with ``seed`` and step it through ``actions``: (observations incl. the first, rewards)."""
    observations = [world.reset(seed=seed)]
    rewards = []
    for action in actions:
        observation, reward = world.step(action)
        observations.append(observation)
        rewards.append(reward)
    return np.array(observations), np.array(rewards)


def population(x, bins: int = 10) -> np.ndarray:
    """Triangular bins over [0, 1], as the worlds' PopulationCode makes them; ``x`` a scalar
    gives (bins,), an array of n values gives (n, bins)."""
    centres = np.linspace(0, 1, bins)
    return np.clip(1 - np.abs(np.asarray(x, dtype=float)[..., None] - centres) * (bins - 1), 0, 1)
