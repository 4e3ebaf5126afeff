"""The BECCA agent: the feature creator and the reinforcement learner, joined.

At each step the agent senses the observation concatenated with its own previous
action (for the mural task 50 + 8 = 58 elements), the feature creator turns that
into feature activity, and the reinforcement learner turns feature activity and
reward into the next action.
"""

from __future__ import annotations

import json
import os
import tempfile
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from .checks import check_scalar, check_vector
from .config import Config
from .feature_creator import FeatureCreator
from .learner import IDLE, ReinforcementLearner

FORMAT = "becca-agent"
FORMAT_VERSION = 2
# Config fields added since a file version, with the values that version's agents ran with:
# a file saved before a field existed loads with the behaviour it was saved with.
_CONFIG_BEFORE = {1: {"cause_action": "summed", "attend_grouped_inputs": False}, 2: {}}


def agent_generator(seed: int | None) -> np.random.Generator:
    """The random generator of an agent (BECCA or a baseline) seeded with ``seed``.

    Derived through a spawn key so that an agent and a world given the same seed
    draw unrelated streams: ``default_rng(s)`` on both sides would correlate the
    agent's choices with the world's draws.
    """
    return np.random.default_rng(
        None if seed is None else np.random.SeedSequence(seed, spawn_key=(1,))
    )


class Agent:
    """A BECCA agent for a world with ``n_observations`` inputs and ``n_actions`` actions.

    Args:
        n_observations: length of the observation vector, every element in [0, 1].
        n_actions: length of the action vector the agent answers with.
        config: thresholds, rates and caps (:class:`becca.Config`; default ``Config()``,
            the paper's version is ``Config.paper()``).
        seed: seed of the agent's random generator (exploration, tie-breaking). The
            same seed and the same inputs give the same actions, bit for bit.
    """

    def __init__(
        self,
        n_observations: int,
        n_actions: int,
        *,
        config: Config | None = None,
        seed: int | None = None,
    ) -> None:
        for name, value in (("n_observations", n_observations), ("n_actions", n_actions)):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise ValueError(f"Agent: {name} must be a positive integer, got {value!r}")
        if config is not None and not isinstance(config, Config):
            raise ValueError(f"Agent: config must be a becca.Config, got {type(config).__name__}")
        self.n_observations = int(n_observations)
        self.n_actions = int(n_actions)
        self.config = config or Config()
        self.seed = seed
        self.rng = agent_generator(seed)
        self.feature_creator = FeatureCreator(self.n_observations + self.n_actions, self.config)
        primitive = (
            self.n_observations if self.config.learner_inputs == "observation+features" else 0
        )
        self._primitive = primitive
        self.learner = ReinforcementLearner(
            primitive + self.config.max_features, self.n_actions, self.config, self.rng
        )
        self.action = np.zeros(self.n_actions)
        self.steps = 0

    def step(self, observation, reward) -> np.ndarray:
        """Sense ``observation`` (n_observations,) in [0, 1] and ``reward`` in [-1, 1]; return the action.

        The action is a float array of shape (n_actions,) in [0, 1]: one element at 1
        (one action) or all zeros (no action). Bad input raises ``ValueError`` naming
        the element and what was expected, and leaves the agent unchanged.
        """
        observation = check_vector(observation, self.n_observations, what="Agent.step observation")
        reward = check_scalar(reward, what="Agent.step reward")
        sensed = np.concatenate([observation, self.action])
        activity = self.feature_creator.step(sensed)
        features = np.concatenate([observation, activity]) if self._primitive else activity
        choice = self.learner.step(features, reward, self._attendable())
        self.action = np.zeros(self.n_actions)
        if choice != IDLE:
            self.action[choice] = 1.0
        self.steps += 1
        return self.action.copy()

    def _attendable(self) -> np.ndarray | None:
        """Which of the learner's features attention may pick (None: all of them).

        Unless ``attend_action_features``: a created feature is left out when its group
        takes in the agent's previous action, directly or through a lower feature (within
        such a group winner-take-all makes every feature's activity depend on that
        action); and, unless ``attend_grouped_inputs``, an input that belongs to a group
        that is kept is left out too, since that group's features stand for it.
        """
        if self.config.attend_action_features:
            return None
        fc = self.feature_creator
        key = (fc.n_groups, fc.n_features)
        if getattr(self, "_attendable_key", None) != key:
            action_inputs = np.zeros(fc.n_inputs, dtype=bool)
            action_inputs[self.n_observations : fc.n_sensed] = True
            represented = np.zeros(fc.n_inputs, dtype=bool)
            for g, members in enumerate(
                fc.groups
            ):  # a group's member features belong to earlier groups
                involves = action_inputs[members].any()
                own = np.flatnonzero(fc.feature_group[: fc.n_features] == g)
                action_inputs[fc.n_sensed + own] = involves
                if not involves and not self.config.attend_grouped_inputs:
                    represented[members] = True
            keep = ~(action_inputs | represented)
            primitive = keep[: self.n_observations] if self._primitive else np.zeros(0, dtype=bool)
            self._attendable_mask = np.concatenate([primitive, keep[fc.n_sensed :]])
            self._attendable_key = key
        return self._attendable_mask

    # --- Introspection ----------------------------------------------------------------------------

    @property
    def n_groups(self) -> int:
        return self.feature_creator.n_groups

    @property
    def n_features(self) -> int:
        return self.feature_creator.n_features

    @property
    def n_pairs(self) -> int:
        return self.learner.n_pairs

    @property
    def groups(self) -> list[np.ndarray]:
        """Each group as the indices of its inputs (observation, then previous action, then features)."""
        return [g.copy() for g in self.feature_creator.groups]

    def feature_vectors(self) -> list[np.ndarray]:
        """Each created feature as a vector over the agent's inputs: observation ++ previous action ++ lower features."""
        return list(self.feature_creator.feature_vectors())

    @property
    def feature_activity(self) -> np.ndarray:
        """The modified (winner-take-all) activity of each created feature at the last step."""
        return self.feature_creator.modified_activity.copy()

    @property
    def attended_feature(self) -> int | None:
        """The created feature attended at the last step, or None (nothing, or a primitive input)."""
        k = self.learner.attended
        if k is None or k < self._primitive:
            return None
        return k - self._primitive

    @property
    def attended_input(self) -> int | None:
        """What the learner attended at the last step, as an index into its features
        (observation elements first when the config gives it primitives)."""
        return self.learner.attended

    @property
    def working_memory(self) -> np.ndarray:
        return self.learner.working_memory[: self._primitive + self.n_features].copy()

    def expected_reward_per_feature(self) -> np.ndarray:
        """The reward map's entry for each created feature: the reward the agent expects when it is active."""
        return self.learner.reward_map[self._primitive : self._primitive + self.n_features].copy()

    def model_pairs(self) -> dict[str, np.ndarray]:
        """The model: per pair its cause's action (-1 for none), the cause's working-memory part,
        its effect (index into the learner's features), its count and (value planner) value."""
        n, l = self.learner.n_pairs, self._primitive + self.n_features
        return {
            "action": self.learner.cause_action[:n].copy(),
            "cause": self.learner.cause_working_memory[:l, :n].T.astype(np.float64),
            "effect": self.learner.effect[:n].copy(),
            "count": self.learner.count[:n].copy(),
            "value": self.learner.value[:n].copy(),
        }

    def summary(self) -> dict[str, Any]:
        return {
            "steps": self.steps,
            "groups": self.n_groups,
            "features": self.n_features,
            "pairs": self.n_pairs,
        }

    # --- Saving and loading -----------------------------------------------------------------------

    def save(self, path: str | os.PathLike) -> None:
        """Write the agent to ``path`` (a .npz archive of arrays and JSON; no pickle), atomically:
        the file is written beside the target and renamed over it, so a crash mid-save
        leaves any previous file intact."""
        path = Path(path)
        meta = {
            "format": FORMAT,
            "version": FORMAT_VERSION,
            "n_observations": self.n_observations,
            "n_actions": self.n_actions,
            "seed": self.seed,
            "steps": self.steps,
            "config": self.config.to_dict(),
            "rng": self.rng.bit_generator.state,
        }
        arrays: dict[str, np.ndarray] = {"meta": np.array(json.dumps(meta)), "action": self.action}
        arrays.update({f"fc.{k}": v for k, v in self.feature_creator.state_arrays().items()})
        arrays.update({f"rl.{k}": v for k, v in self.learner.state_arrays().items()})
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
        try:
            with os.fdopen(fd, "wb") as f:
                np.savez_compressed(f, **arrays)
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise

    @classmethod
    def load(cls, path: str | os.PathLike) -> "Agent":
        """Read an agent written by :meth:`save`. It continues exactly as the saved agent would have.

        Raises ``ValueError`` naming the file when it is truncated, corrupt, or not a BECCA agent.
        """
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as archive:
                arrays = {name: archive[name] for name in archive.files}
        except FileNotFoundError:
            raise
        except (OSError, ValueError, zipfile.BadZipFile, EOFError, KeyError) as error:
            raise ValueError(
                f"{path}: not a readable BECCA agent file (truncated or corrupt?): {error}"
            ) from None
        try:
            meta = json.loads(str(arrays["meta"]))
        except (KeyError, json.JSONDecodeError) as error:
            raise ValueError(
                f"{path}: not a BECCA agent file (no valid metadata: {error})"
            ) from None
        if not isinstance(meta, dict) or meta.get("format") != FORMAT:
            raise ValueError(
                f"{path}: not a BECCA agent file (format {meta.get('format') if isinstance(meta, dict) else None!r})"
            )
        version = meta.get("version")
        if version not in _CONFIG_BEFORE:
            raise ValueError(
                f"{path}: BECCA agent file version {version!r}, this code reads versions {sorted(_CONFIG_BEFORE)}"
            )
        try:
            config = Config.from_dict({**_CONFIG_BEFORE[version], **meta["config"]})
            agent = cls(meta["n_observations"], meta["n_actions"], config=config, seed=meta["seed"])
            agent.rng.bit_generator.state = meta["rng"]
            agent.steps = int(meta["steps"])
            agent.action = np.array(arrays["action"], dtype=np.float64)
            agent.feature_creator.load_arrays(
                {k[3:]: v for k, v in arrays.items() if k.startswith("fc.")}
            )
            agent.learner.load_arrays({k[3:]: v for k, v in arrays.items() if k.startswith("rl.")})
        except (KeyError, ValueError, TypeError) as error:
            raise ValueError(
                f"{path}: BECCA agent file is inconsistent or incomplete: {error}"
            ) from None
        return agent
