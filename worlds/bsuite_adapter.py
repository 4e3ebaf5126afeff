"""bsuite experiments as BECCA worlds: ``worlds.make("bsuite:deep_sea/0")``.

Any id of DeepMind's Behaviour Suite (``bsuite.sweep.SWEEP``: ``experiment/index``, 468
of them) becomes a world built on bsuite's own ``dm_env`` environment, following the
``gym:`` and ``dmc:`` adapters' conventions:

- **Observations.** The observation array is flattened (row-major) and each element is
  encoded by its kind, fixed per experiment in :data:`ELEMENTS` from bsuite's code (the
  only spec with bounds, catch's ``BoundedArray`` [0, 1], agrees with it):

  - ``unit``: a value already in [0, 1] (grid cells, bits, pixel intensities), passed
    as it is (clipped);
  - ``levels``: one of a known finite set of values (memory's context bits -1/0/+1,
    discounting_chain's context -1..4), one-hot over the set (nearest level);
  - ``range``: a continuous value in a known [low, high] (time fractions, positions,
    cartpole's sin and cos while the pole is up), ``bins`` overlapping population-code
    bins (:class:`~worlds.continuous.BoxCode`); values outside saturate the end bins;
  - ``warmup``: a continuous value with no bound (cartpole's velocities), coded like
    ``range`` over the span seen in a warm-up of ``warmup`` random-action steps on a
    separate copy of the task (seeded ``warmup_seed``, the same whatever the world's
    seed), widened by 10% of the span on both sides.

  The agent gets the concatenated codes, a flat vector in [0, 1]
  (:meth:`BsuiteWorld.observation_names` names each element).
- **Actions.** One element per bsuite action; the largest element above 0.5 wins (ties:
  the lowest index), and when none is above 0.5 the ``default_action`` is taken: the
  experiment's "do nothing" action where it has one (cartpole's and mountain_car's
  action 1), else action 0. As in the ``gym:`` adapter for Discrete actions.
- **Reward.** bsuite's CSV logger (``results_dir``) wraps the raw task, so it records
  the true reward. The agent gets ``clip(reward_scale * reward - offset * unit + goal *
  unit * reached, -1, 1)``, where ``unit`` is the setting's ``reward_scale`` (1 where it
  has none) and, by :data:`REWARD_DEFAULTS`: ``reward_scale`` is 1 except
  discounting_chain's 1/1.1 (its best arm pays 1.1, which clipping would make equal to 1);
  cartpole's ``offset`` is 1, so a balanced step is 0 and the fall -1, as ``gym:CartPole``'s
  default mapping (bsuite pays 1 on every balanced step and 0 on the fall); mountain_car's
  native reward is a cost of -1 on every step, nothing for an agent that never sees an
  episode end, so its ``offset`` of -1 removes it and ``goal`` pays one unit on the step
  that reaches the goal (position >= 0.5). Noise is kept, and the ``_scale`` experiments
  are not undone (their small rewards stay small, large ones saturate at +-1) except in
  the offset and the goal, which are in their unit.
- **Episodes.** The continual agent steps across episode ends: when bsuite's episode
  ends, the world returns that step's reward with the first observation of the next
  episode (the terminal observation is not shown) and counts it in
  :attr:`BsuiteWorld.episodes`. After ``bsuite_num_episodes`` episodes (bsuite's
  experiment length) :attr:`BsuiteWorld.finished` is True and further steps leave the
  task alone (the same observation, reward 0, counted in :attr:`BsuiteWorld.idle_steps`),
  so a runner may overshoot without touching the log.
- **Seeds.** Where bsuite's setting leaves the task's ``seed`` to chance (``None``), the
  world's seed draws it, so a run is reproducible; bsuite's scoring does not read it.

The mnist experiments need the MNIST files, which bsuite downloads into ``/tmp/mnist``;
where that fails the world says so in one line.
"""

from __future__ import annotations

import inspect
from typing import Any

import numpy as np

from becca.checks import check_seed
from becca.world import World
from worlds.continuous import BoxCode
from worlds.options import check_option
from worlds.registry import register_prefix

from .closing import Closable

#: Where bsuite keeps the MNIST files (``bsuite.utils.datasets.load_mnist``'s default).
MNIST_DIR = "/tmp/mnist"
# The level sets of ``levels`` elements.
_CONTEXT_BITS = (-1.0, 0.0, 1.0)
_SIGN = (-1.0, 1.0)


def _cartpole(size: int, setting: dict) -> list[tuple]:
    # (x, x_dot, sin, cos, theta_dot, time) scaled by bsuite; the episode ends when
    # cos(theta) <= 0.8 (so |sin| < 0.6) or |x| >= x_threshold (the scaled x in (-1, 1)).
    return [
        ("range", -1.0, 1.0),
        ("warmup",),
        ("range", -0.6, 0.6),
        ("range", 0.8, 1.0),
        ("warmup",),
        ("range", 0.0, 1.0),
    ]


def _swingup(size: int, setting: dict) -> list[tuple]:
    # The pole swings full circle; two +-1 flags (cart centred, pole slow).
    return [
        ("range", -1.0, 1.0),
        ("warmup",),
        ("range", -1.0, 1.0),
        ("range", -1.0, 1.0),
        ("warmup",),
        ("range", 0.0, 1.0),
        ("levels", _SIGN),
        ("levels", _SIGN),
    ]


def _mountain_car(size: int, setting: dict) -> list[tuple]:
    # (position in [-1.2, 0.6], velocity in [-0.07, 0.07], time fraction).
    return [("range", -1.2, 0.6), ("range", -0.07, 0.07), ("range", 0.0, 1.0)]


def _memory(size: int, setting: dict) -> list[tuple]:
    # (time left in [0, 1], the query bit's index on the last step, context bits -1/+1 on the first).
    queries = tuple(float(q) for q in range(max(1, size - 2)))
    return [("range", 0.0, 1.0), ("levels", queries)] + [("levels", _CONTEXT_BITS)] * (size - 2)


def _umbrella(size: int, setting: dict) -> list[tuple]:
    # (need umbrella, have umbrella, time left, distractor bits).
    return [("unit",), ("unit",), ("range", 0.0, 1.0)] + [("unit",)] * (size - 3)


def _discounting_chain(size: int, setting: dict) -> list[tuple]:
    # (context: -1 before the choice, then the arm chosen, 0..4; time fraction).
    return [("levels", (-1.0, 0.0, 1.0, 2.0, 3.0, 4.0)), ("range", 0.0, 1.0)]


def _unit(size: int, setting: dict) -> list[tuple]:
    return [("unit",)] * size


#: Each experiment family's observation elements: ``f(number of elements, setting) -> kinds``.
ELEMENTS = {
    "bandit": _unit,  # a constant 1
    "catch": _unit,  # the 10x5 board, 0/1 (the spec's bounds)
    "deep_sea": _unit,  # the NxN board, one-hot (all zero after the last row)
    "mnist": _unit,  # 28x28 pixel intensities in [0, 1]
    "cartpole_swingup": _swingup,
    "cartpole": _cartpole,
    "mountain_car": _mountain_car,
    "memory": _memory,
    "umbrella": _umbrella,
    "discounting_chain": _discounting_chain,
}
#: Families whose observations are discrete (no ``warmup`` element and no physics): the
#: ones where the tabular Q-learning baseline applies.
TABULAR = ("bandit", "catch", "deep_sea", "memory", "umbrella", "discounting_chain")
#: The agent's reward map by family (see the module docstring): ``reward_scale``, and the
#: ``offset`` removed from every step and the ``goal`` paid, in the setting's reward unit.
REWARD_DEFAULTS: dict[str, dict[str, Any]] = {
    "discounting_chain": {"reward_scale": 1.0 / 1.1},
    "cartpole": {"offset": 1.0},
    "mountain_car": {"offset": -1.0, "goal": 1.0},
}
#: Whether a step's raw observation reached the goal that ``goal`` pays, by family.
AT_GOAL = {"mountain_car": lambda raw: raw[0] >= 0.5}
#: Each family's "do nothing" action, the default when no element is pressed.
NO_OP = {"cartpole": 1, "mountain_car": 1}
# Longest episode of each family, steps, for runners' budgets: f(setting).
_MAX_EPISODE = {
    "bandit": lambda s: 1,
    "mnist": lambda s: 1,
    "catch": lambda s: 9,
    "deep_sea": lambda s: int(s["size"]),
    "memory_len": lambda s: int(s["memory_length"]) + 1,
    "memory_size": lambda s: 3,
    "umbrella_length": lambda s: int(s["chain_length"]),
    "umbrella_distract": lambda s: 20,
    "discounting_chain": lambda s: 100,
    "cartpole": lambda s: 1001,
    "mountain_car": lambda s: 1000,
}


def family(experiment: str) -> str:
    """The family of an experiment: ``"cartpole_noise"`` -> ``"cartpole"``, ``"memory_len"`` -> ``"memory"``."""
    try:
        return _lookup({name: name for name in ELEMENTS}, experiment)
    except KeyError:
        raise ValueError(
            f"bsuite experiment {experiment!r} has no known observation layout"
        ) from None


def _lookup(table: dict, experiment: str):
    """The entry of ``table`` whose key is the longest prefix of ``experiment``."""
    for name in sorted(table, key=len, reverse=True):
        if experiment.startswith(name):
            return table[name]
    raise KeyError(experiment)


def _sweep():
    """``bsuite.sweep``, or an ImportError saying how to install bsuite."""
    try:
        from bsuite import sweep
    except ImportError:
        raise ImportError(
            "bsuite: worlds need the bsuite package: .venv/bin/pip install -e '.[bsuite]'"
        ) from None
    return sweep


def parse_id(bsuite_id: str) -> tuple[str, int]:
    """``"deep_sea/3"`` -> ``("deep_sea", 3)``; a one-line ``ValueError`` naming the valid form otherwise."""
    sweep = _sweep()

    if bsuite_id not in sweep.SETTINGS:
        experiments = sorted({i.split(sweep.SEPARATOR)[0] for i in sweep.SWEEP})
        counts = {
            e: sum(1 for i in sweep.SWEEP if i.startswith(e + sweep.SEPARATOR)) for e in experiments
        }
        name = str(bsuite_id).split(sweep.SEPARATOR)[0]
        where = (
            f"{name} has indices 0..{counts[name] - 1}"
            if name in counts
            else "the experiments are " + ", ".join(experiments)
        )
        raise ValueError(
            f"unknown bsuite id {bsuite_id!r}: expected 'experiment/index', e.g. deep_sea/0; {where}"
        )
    experiment, index = bsuite_id.split(sweep.SEPARATOR)
    return experiment, int(index)


def num_episodes(bsuite_id: str) -> int:
    """bsuite's length of the experiment ``bsuite_id``, episodes."""
    sweep = _sweep()
    parse_id(bsuite_id)
    return int(sweep.EPISODES[bsuite_id])


def max_episode_steps(bsuite_id: str) -> int:
    """The longest an episode of ``bsuite_id`` can be, steps (from bsuite's code)."""
    sweep = _sweep()
    experiment, _ = parse_id(bsuite_id)
    return int(_lookup(_MAX_EPISODE, experiment)(sweep.SETTINGS[bsuite_id]))


def max_steps(bsuite_id: str) -> int:
    """An upper bound of the steps a whole run of ``bsuite_id`` takes."""
    return num_episodes(bsuite_id) * max_episode_steps(bsuite_id)


def _load(experiment: str, setting: dict, seed: int | None):
    """bsuite's environment for ``experiment`` with ``setting`` (and ``seed`` where bsuite leaves it to chance)."""
    from bsuite import bsuite as loader

    factory = loader.EXPERIMENT_NAME_TO_ENVIRONMENT[experiment]
    kwargs = dict(setting)
    parameter = inspect.signature(factory).parameters.get("seed")
    if parameter is not None:
        default = None if parameter.default is inspect.Parameter.empty else parameter.default
        chance = kwargs.get("seed", default) is None
    if parameter is not None and chance and seed is not None:
        kwargs["seed"] = int(seed)
    try:
        return factory(**kwargs)
    except OSError as error:  # mnist: no MNIST files and no network to fetch them
        raise ValueError(
            f"bsuite {experiment}: needs the MNIST files in {MNIST_DIR} and could not fetch them ({error})"
        ) from None


@register_prefix("bsuite", "a bsuite experiment id 'experiment/index', e.g. bsuite:deep_sea/0")
class BsuiteWorld(Closable, World):
    """A bsuite experiment as a BECCA world; see the module docstring.

    Options (validated; the error names the allowed range):
        results_dir: a directory for bsuite's CSV log of this run (``bsuite_id_-_<id>.csv``,
            rewritten from the first episode at each reset); None (default) logs nothing.
        bins: population-code bins per ``range`` or ``warmup`` element, [3, 25].
        warmup: warm-up steps for the ``warmup`` elements, [1, 1e6].
        warmup_seed: seed of the warm-up, [0, 2**31 - 1].
        default_action: the action taken when no element is above 0.5; None (default):
            the experiment's :data:`NO_OP`, else 0.
        reward_scale: the agent's reward per unit of bsuite's, [0.001, 1000]; None
            (default): :data:`REWARD_DEFAULTS`, else 1.
    """

    def __init__(
        self,
        bsuite_id: str,
        *,
        results_dir: str | None = None,
        bins: int = 7,
        warmup: int = 2000,
        warmup_seed: int = 0,
        default_action: int | None = None,
        reward_scale: float | None = None,
    ) -> None:
        sweep = _sweep()
        self.experiment, _ = parse_id(bsuite_id)
        self.bsuite_id = bsuite_id
        name = self.name = f"bsuite:{bsuite_id}"
        self.family = family(self.experiment)
        defaults = REWARD_DEFAULTS.get(self.family, {})
        options = dict(
            results_dir=None if results_dir is None else str(results_dir),
            bins=check_option(name, "bins", bins, 3, 25, integer=True),
            warmup=check_option(name, "warmup", warmup, 1, 1_000_000, integer=True),
            warmup_seed=check_option(name, "warmup_seed", warmup_seed, 0, 2**31 - 1, integer=True),
            default_action=default_action,
            reward_scale=check_option(
                name,
                "reward_scale",
                defaults.get("reward_scale", 1.0) if reward_scale is None else reward_scale,
                0.001,
                1000.0,
            ),
        )
        super().__init__(**options)
        self.setting = dict(sweep.SETTINGS[bsuite_id])
        self.reward_scale = options["reward_scale"]
        # The offset and the goal are in the setting's reward unit (its reward_scale, else 1).
        self.unit = float(self.setting.get("reward_scale", 1.0))
        self.offset = float(defaults.get("offset", 0.0))
        self.goal = float(defaults.get("goal", 0.0))
        env = _load(self.experiment, self.setting, options["warmup_seed"])
        self.bsuite_num_episodes = int(env.bsuite_num_episodes)
        self.n_actions = int(env.action_spec().num_values)
        choice = NO_OP.get(self.family, 0) if default_action is None else default_action
        self.default_action = check_option(
            name, "default_action", choice, 0, self.n_actions - 1, integer=True
        )
        size = int(np.prod(env.observation_spec().shape))
        self.kinds = ELEMENTS[self.family](size, self.setting)
        self._make_code(env, options["bins"], options["warmup"], options["warmup_seed"])
        self.episodes = 0
        self.env_steps = 0
        self.idle_steps = 0
        self.env = None
        self._observation = np.zeros(self.n_observations)
        self._raw = np.zeros(size)
        self.raw_reward = 0.0

    # Encoding ---------------------------------------------------------------------------------

    def _make_code(self, env, bins: int, warmup: int, seed: int) -> None:
        self._unit = [i for i, k in enumerate(self.kinds) if k[0] == "unit"]
        self._levels = [(i, np.asarray(k[1])) for i, k in enumerate(self.kinds) if k[0] == "levels"]
        self._coded = [i for i, k in enumerate(self.kinds) if k[0] in ("range", "warmup")]
        low = np.array(
            [self.kinds[i][1] if self.kinds[i][0] == "range" else 0.0 for i in self._coded]
        )
        high = np.array(
            [self.kinds[i][2] if self.kinds[i][0] == "range" else 1.0 for i in self._coded]
        )
        learn = np.array([self.kinds[i][0] == "warmup" for i in self._coded], dtype=bool)
        if learn.any():
            samples = self._warmup_samples(env, warmup, seed)[:, self._coded]
            learned = BoxCode.from_samples(samples, bins)
            low[learn], high[learn] = learned.low[learn], learned.high[learn]
        self.code = BoxCode(low, high, bins) if self._coded else None
        self.n_observations = (
            len(self._unit)
            + sum(levels.size for _, levels in self._levels)
            + (self.code.n_outputs if self.code else 0)
        )

    def _warmup_samples(self, env, steps: int, seed: int) -> np.ndarray:
        """Raw observations of ``steps`` steps of uniformly random actions on ``env``."""
        rng = np.random.default_rng(seed)
        samples = [np.asarray(env.reset().observation, dtype=np.float64).ravel()]
        for _ in range(steps - 1):
            time_step = env.step(int(rng.integers(self.n_actions)))
            samples.append(np.asarray(time_step.observation, dtype=np.float64).ravel())
        return np.array(samples)

    def encode(self, raw: np.ndarray) -> np.ndarray:
        """The agent's observation, in [0, 1], for bsuite's observation ``raw``."""
        raw = np.asarray(raw, dtype=np.float64).ravel()
        parts = [np.clip(raw[self._unit], 0.0, 1.0)]
        for i, levels in self._levels:
            hot = np.zeros(levels.size)
            hot[int(np.argmin(np.abs(levels - raw[i])))] = 1.0
            parts.append(hot)
        if self.code is not None:
            parts.append(self.code.encode(raw[self._coded]))
        return np.concatenate(parts)

    def observation_names(self) -> list[str]:
        """``element[i]`` for unit elements, ``element[i]=level`` for levels, ``element[i].bin[k]`` for coded ones."""
        names = [f"element[{i}]" for i in self._unit]
        names += [f"element[{i}]={v:g}" for i, levels in self._levels for v in levels]
        if self.code is not None:
            names += [
                f"element[{i}].bin[{k}]" for i in self._coded for k in range(self.code.code.n_bins)
            ]
        return names

    # Actions and rewards ----------------------------------------------------------------------

    def bsuite_action(self, action: np.ndarray) -> int:
        """The bsuite action for an action vector: the largest element above 0.5, else the default."""
        action = np.asarray(action, dtype=np.float64)
        if action.shape != (self.n_actions,):
            raise ValueError(
                f"{self.name}: expected an action of shape ({self.n_actions},), got {action.shape}"
            )
        best = int(np.argmax(action))
        return best if action[best] > 0.5 else self.default_action

    def agent_reward(self, reward: float, raw: np.ndarray) -> float:
        """The agent's reward, in [-1, 1], for bsuite's ``reward`` on a step that showed ``raw``."""
        shift = -self.offset * self.unit
        if self.goal and AT_GOAL[self.family](raw):
            shift += self.goal * self.unit
        return float(np.clip(self.reward_scale * reward + shift, -1.0, 1.0))

    # The World interface ----------------------------------------------------------------------

    def reset(self, seed: int | None = None) -> np.ndarray:
        self.rng = np.random.default_rng(check_seed(seed, what=f"{self.name}.reset seed"))
        env = _load(self.experiment, self.setting, int(self.rng.integers(2**31)))
        if self.options["results_dir"] is not None:
            from bsuite.logging import csv_logging

            env = csv_logging.wrap_environment(
                env, self.bsuite_id, self.options["results_dir"], overwrite=True
            )
        self.env = env
        self.episodes = self.env_steps = self.idle_steps = 0
        self.raw_reward = 0.0
        return self._show(env.reset().observation)

    def _show(self, raw) -> np.ndarray:
        self._raw = np.asarray(raw, dtype=np.float64).ravel()
        self._observation = self.encode(self._raw)
        return self._observation

    @property
    def finished(self) -> bool:
        """True once bsuite's ``bsuite_num_episodes`` episodes have ended."""
        return self.episodes >= self.bsuite_num_episodes

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float]:
        if self.env is None:
            raise RuntimeError(f"{self.name}: call reset() before step()")
        choice = self.bsuite_action(action)
        if self.finished:
            self.idle_steps += 1
            self.raw_reward = 0.0
            return self._observation, 0.0
        time_step = self.env.step(choice)
        self.env_steps += 1
        self.raw_reward = float(time_step.reward or 0.0)
        raw = np.asarray(time_step.observation, dtype=np.float64).ravel()
        reward = self.agent_reward(self.raw_reward, raw)
        if time_step.last():
            self.episodes += 1
            if self.finished:
                return self._show(raw), reward
            return self._show(self.env.reset().observation), reward
        return self._show(raw), reward

    def state(self) -> dict[str, Any]:
        return {
            "episodes": self.episodes,
            "env_steps": self.env_steps,
            "raw_reward": self.raw_reward,
            "observation": np.round(self._raw[:16], 5).tolist(),
        }
