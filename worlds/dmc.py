"""dm_control suite tasks as BECCA worlds: ``worlds.make("dmc:reacher-easy")``.

Any ``domain-task`` of ``dm_control.suite.ALL_TASKS`` (``dmc:cartpole-balance``,
``dmc:walker-walk``, ...) becomes a world:

- **Observations.** The suite's observation dict is flattened (keys in the suite's
  order, each array row-major) and every element is encoded by :class:`BoxCode`: scaled
  to [0, 1] by its range, then ``bins`` overlapping population-code bins. Each
  element's range is, first found first:

  1. the option ``ranges`` (observation key -> (low, high), applied to every element
     of that key);
  2. the bounds the spec or the physics gives (:func:`known_bounds`): a
     ``BoundedArraySpec``'s minimum and maximum; unit-vector elements (the cosines and
     sines of ``cartpole``'s ``position``, ``pendulum``'s ``orientation``, ``acrobot``'s
     and ``walker``'s ``orientations``) in [-1, 1]; a limited joint's range (the cart's
     slider, [-1.8, 1.8] m). So a goal state is never outside the code: an upright
     swingup pole (cos = 1) and one 20 degrees off encode differently, although random
     actions never swing it up;
  3. a warm-up: ``warmup`` steps of random one-hot actions (or none), in episodes of at
     most 100 steps so that many initial states are seen, on the task seeded
     ``warmup_seed``; each element's observed [min, max] is widened by 10% of its span
     on both sides. The warm-up is the same whatever the world's seed, so the code does
     not change between runs. Velocities have no bound in the suite and come from here.
- **Actions.** Each actuator gets signed steps of each of ``magnitudes`` (fractions of
  its half-range), ``[+m1, +m2, ..., -m1, -m2, ...]`` per actuator
  (:class:`CommandActions`). ``mode="levels"`` (default): the command is the centre of
  the actuator's range plus this step's steps, so no action means zero torque on a
  symmetric range; ``mode="increment"``: a held command moved by the steps.
  An actuator the suite leaves unbounded (beyond +-1e6: ``lqr``'s, +-1e10) is commanded
  within ``+-action_limit`` (default 1): half its range was a force of 5e9, which sent
  ``lqr`` unstable within a few hundred steps of random actions (MuJoCo's PhysicsError).
- **Reward.** The suite's reward mapped by
  ``clip(reward_scale * (reward - reward_offset), -1, 1)``; the defaults keep it as it
  is, ``reward_offset=0.5, reward_scale=2`` makes it signed. Every task's reward is in
  [0, 1] but ``lqr``'s: ``1 - (0.5 |position|^2 + 0.05 |control|^2)``, at most 1, about
  0 at its start states (on a sphere of radius sqrt(2)), unbounded below. Several tasks
  pay only at a goal that random actions do not reach (point_mass, reacher-hard,
  finger-spin): their reward stays 0, which ``becca run`` reports (docs/ecosystem.md).
- **Episodes.** When the suite's episode ends (its time limit, 1000 steps for most
  tasks) the world returns that step's reward with the first observation of the next
  episode, and counts it in :attr:`DmcWorld.episodes` (the runner reports it in
  ``result.extra["episodes"]``).

There is no expert (``has_expert`` is False). :meth:`DmcWorld.render` draws the
suite's camera 0 with MuJoCo's default shadows, about 30 ms a frame here: for logs only.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from becca.checks import check_seed
from becca.world import World
from worlds import register_prefix
from worlds.continuous import BoxCode, CommandActions, check_magnitudes, check_mode, map_reward
from worlds.options import check_option

from .closing import Closable

# Longest warm-up episode, steps: short episodes show the task's spread of initial states.
WARMUP_EPISODE = 100


def _unit(physics, size: int) -> tuple[np.ndarray, np.ndarray]:
    """Unit-vector elements (cosines, sines, rotation-matrix entries): [-1, 1]."""
    return np.full(size, -1.0), np.full(size, 1.0)


def _cartpole_position(physics, size: int) -> tuple[np.ndarray, np.ndarray]:
    """The cart's position (the slider joint's range, m), then each pole's cos and sin."""
    low, high = _unit(physics, size)
    low[0], high[0] = physics.named.model.jnt_range["slider"]
    return low, high


#: Observation bounds the suite's physics gives, by domain and observation key: a function
#: (physics, number of elements) -> (low, high) arrays.
PHYSICS_BOUNDS = {
    "cartpole": {"position": _cartpole_position},
    "pendulum": {"orientation": _unit},
    "acrobot": {"orientations": _unit},
    "walker": {"orientations": _unit},
}


def known_bounds(domain: str, env) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Observation key -> (low, high) per element, for the keys whose bounds are known.

    From the observation spec when it is a ``BoundedArraySpec`` with finite bounds, else
    from :data:`PHYSICS_BOUNDS`. Keys not listed need a warm-up.
    """
    bounds = {}
    for key, spec in env.observation_spec().items():
        size = int(np.prod(spec.shape))
        low = np.asarray(getattr(spec, "minimum", np.nan), dtype=np.float64)
        high = np.asarray(getattr(spec, "maximum", np.nan), dtype=np.float64)
        if np.isfinite(low).all() and np.isfinite(high).all() and (high > low).all():
            bounds[key] = (
                np.broadcast_to(low, spec.shape).ravel(),
                np.broadcast_to(high, spec.shape).ravel(),
            )
        elif key in PHYSICS_BOUNDS.get(domain, {}):
            bounds[key] = PHYSICS_BOUNDS[domain][key](env.physics, size)
    return bounds


def _suite():
    """``dm_control.suite``, imported after the offscreen GL backend is chosen (dm_control binds it on import)."""
    from worlds.render import ensure_backend

    ensure_backend()
    from dm_control import suite

    return suite


def unbounded_to_limit(low, high, limit: float) -> tuple[np.ndarray, np.ndarray]:
    """Actuator bounds with each beyond +-:data:`UNBOUNDED` replaced by +-``limit``."""
    low = np.array(low, dtype=np.float64).ravel()
    high = np.array(high, dtype=np.float64).ravel()
    low[~(low > -UNBOUNDED)] = -limit
    high[~(high < UNBOUNDED)] = limit
    return low, high


def parse_task(name: str) -> tuple[str, str]:
    """``"reacher-easy"`` -> ``("reacher", "easy")``; ``ValueError`` listing the suite's tasks otherwise."""
    suite = _suite()
    domain, _, task = name.partition("-")
    if (domain, task) not in suite.ALL_TASKS:
        known = ", ".join(f"{d}-{t}" for d, t in suite.ALL_TASKS)
        raise ValueError(
            f"unknown dm_control suite task {name!r} (expected 'domain-task'); the suite's tasks are: {known}"
        )
    return domain, task


# Actuator bounds beyond this are unbounded (lqr's are +-1e10).
UNBOUNDED = 1e6


@register_prefix(
    "dmc", "a dm_control suite task 'domain-task', e.g. dmc:reacher-easy, dmc:cartpole-balance"
)
class DmcWorld(Closable, World):
    """A dm_control suite task as a BECCA world; see the module docstring.

    Options (validated; the error names the allowed range):
        bins: population-code bins per observation element, [3, 25].
        magnitudes: step sizes per actuator, 1 to 6 fractions of its half-range in [0.01, 1].
        mode: ``"levels"`` or ``"increment"``.
        ranges: observation key -> (low, high); the keys not given use their known bounds
            (:func:`known_bounds`) or a warm-up.
        warmup: warm-up steps for the ranges not given, [0, 1e6] (at least 1 when some are needed).
        warmup_seed: seed of the warm-up task and actions, [0, 2**31 - 1].
        reward_scale, reward_offset: the reward mapping, scale in [0.001, 1000], offset in [-1000, 1000].
        time_limit: seconds per episode, [0.1, 1e5], or None for the task's own limit.
        action_limit: the command range +-action_limit of an actuator the suite leaves
            unbounded (lqr's), [0.001, 1e6].
        render_size: side of the :meth:`render` frame, pixels, [16, 480].
    """

    def __init__(
        self,
        task: str,
        *,
        bins: int = 7,
        magnitudes: Sequence[float] = (0.5, 1.0),
        mode: str = "levels",
        ranges: Mapping[str, tuple[float, float]] | None = None,
        warmup: int = 2000,
        warmup_seed: int = 0,
        reward_scale: float = 1.0,
        reward_offset: float = 0.0,
        time_limit: float | None = None,
        action_limit: float = 1.0,
        render_size: int = 120,
    ) -> None:
        name = f"dmc:{task}"
        self.name = name
        self.domain, self.task_name = parse_task(task)
        options = dict(
            bins=check_option(name, "bins", bins, 3, 25, integer=True),
            magnitudes=check_magnitudes(name, magnitudes),
            mode=check_mode(name, mode),
            ranges=None if ranges is None else dict(ranges),
            warmup=check_option(name, "warmup", warmup, 0, 1_000_000, integer=True),
            warmup_seed=check_option(name, "warmup_seed", warmup_seed, 0, 2**31 - 1, integer=True),
            reward_scale=check_option(name, "reward_scale", reward_scale, 0.001, 1000.0),
            reward_offset=check_option(name, "reward_offset", reward_offset, -1000.0, 1000.0),
            time_limit=None
            if time_limit is None
            else check_option(name, "time_limit", time_limit, 0.1, 1e5),
            action_limit=check_option(name, "action_limit", action_limit, 0.001, 1e6),
            render_size=check_option(name, "render_size", render_size, 16, 480, integer=True),
        )
        super().__init__(**options)
        self.reward_scale, self.reward_offset = options["reward_scale"], options["reward_offset"]
        self.render_size = options["render_size"]
        self.env = self._load(options["warmup_seed"])
        self.timestep = float(self.env.control_timestep())
        spec = self.env.action_spec()
        low, high = unbounded_to_limit(spec.minimum, spec.maximum, options["action_limit"])
        self.actions = CommandActions(low, high, options["magnitudes"], options["mode"])
        self.n_actions = self.actions.n_actions
        self.keys = list(self.env.observation_spec())
        self.sizes = [int(np.prod(s.shape)) for s in self.env.observation_spec().values()]
        #: Names of the encoded elements, e.g. ``["position[0]", "position[1]", "to_target[0]", ...]``.
        self.element_names = [
            key if size == 1 else f"{key}[{i}]"
            for key, size in zip(self.keys, self.sizes)
            for i in range(size)
        ]
        self.code = self._make_code(
            options["ranges"], options["warmup"], options["warmup_seed"], options["bins"]
        )
        self.n_observations = self.code.n_outputs
        self.episodes = 0
        self._time_step = None
        self._renderer = None

    def _load(self, seed: int):
        kwargs = (
            {} if self.options["time_limit"] is None else {"time_limit": self.options["time_limit"]}
        )
        return _suite().load(
            self.domain, self.task_name, task_kwargs={"random": int(seed), **kwargs}
        )

    def _flatten(self, observation: Mapping[str, np.ndarray]) -> np.ndarray:
        return np.concatenate(
            [np.asarray(observation[key], dtype=np.float64).ravel() for key in self.keys]
        )

    def _make_code(self, ranges, warmup: int, seed: int, bins: int) -> BoxCode:
        ranges = ranges or {}
        unknown = [key for key in ranges if key not in self.keys]
        if unknown:
            raise ValueError(
                f"{self.name} option 'ranges': no observation {unknown[0]!r}; the observations are: {', '.join(self.keys)}"
            )
        known = known_bounds(self.domain, self.env)
        low, high = np.zeros(sum(self.sizes)), np.zeros(sum(self.sizes))
        missing = np.ones(low.size, dtype=bool)
        start = 0
        for key, size in zip(self.keys, self.sizes):
            if key in ranges:
                try:
                    lo, hi = (float(v) for v in ranges[key])
                except (TypeError, ValueError):
                    raise ValueError(
                        f"{self.name} option 'ranges'[{key!r}]: expected (low, high) with low < high, got {ranges[key]!r}"
                    ) from None
                if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
                    raise ValueError(
                        f"{self.name} option 'ranges'[{key!r}]: expected finite (low, high) with low < high, got {ranges[key]!r}"
                    )
                low[start : start + size], high[start : start + size] = lo, hi
                missing[start : start + size] = False
            elif key in known:
                low[start : start + size], high[start : start + size] = known[key]
                missing[start : start + size] = False
            start += size
        if missing.any():
            if warmup < 1:
                names = sorted(
                    {self.element_names[i].split("[")[0] for i in np.flatnonzero(missing)}
                )
                raise ValueError(
                    f"{self.name}: option 'warmup' is 0 but no range is given for {', '.join(names)}; give them in 'ranges' or set warmup >= 1"
                )
            learned = BoxCode.from_samples(self._warmup_samples(warmup, seed), bins)
            low[missing], high[missing] = learned.low[missing], learned.high[missing]
        return BoxCode(low, high, bins)

    def _warmup_samples(self, steps: int, seed: int) -> np.ndarray:
        """Observations of ``steps`` steps of random one-hot actions (or none), in episodes of at most WARMUP_EPISODE steps."""
        rng = np.random.default_rng(seed)
        time_step = self.env.reset()
        samples = [self._flatten(time_step.observation)]
        choices = np.eye(self.n_actions + 1, self.n_actions)  # the last row is "no action"
        for _ in range(steps - 1):
            time_step = self.env.step(self.actions.apply(choices[rng.integers(self.n_actions + 1)]))
            if time_step.last() or len(samples) % WARMUP_EPISODE == 0:
                time_step = self.env.reset()
            samples.append(self._flatten(time_step.observation))
        self.actions.reset()
        return np.array(samples)

    def reset(self, seed: int | None = None) -> np.ndarray:
        self.rng = np.random.default_rng(check_seed(seed, what=f"{self.name}.reset seed"))
        self.env.task.random.seed(int(self.rng.integers(2**31)))
        self.episodes = 0
        self.actions.reset()
        self._time_step = self.env.reset()
        return self.code.encode(self._flatten(self._time_step.observation))

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float]:
        if self._time_step is None:
            raise RuntimeError(f"{self.name}: call reset() before step()")
        time_step = self.env.step(self.actions.apply(action))
        reward = map_reward(time_step.reward or 0.0, self.reward_scale, self.reward_offset)
        if time_step.last():
            self.episodes += 1
            self.actions.reset()
            time_step = self.env.reset()
        self._time_step = time_step
        return self.code.encode(self._flatten(time_step.observation)), reward

    def observation_names(self) -> list[str]:
        """Each encoded element's bins: ``position[0].bin[0]``, ... (see :attr:`element_names`)."""
        bins = self.code.code.n_bins
        return [f"{element}.bin[{k}]" for element in self.element_names for k in range(bins)]

    def state(self) -> dict[str, Any]:
        physics = self.env.physics
        return {
            "episodes": self.episodes,
            "time": round(float(physics.data.time), 4),
            "qpos": np.round(physics.data.qpos, 4).tolist(),
            "command": np.round(self.actions.command, 4).tolist(),
        }

    def render(self) -> np.ndarray:
        """The suite's camera 0, uint8 (render_size, render_size, 3)."""
        physics = self.env.physics
        if (
            self._renderer is None
            or self._renderer.model is not physics.model.ptr
            or self._renderer.data is not physics.data.ptr
        ):
            from worlds.render import OffscreenCamera

            self.close_renderer()
            self._renderer = OffscreenCamera(
                physics.model.ptr, physics.data.ptr, 0, self.render_size, self.render_size
            )
        return self._renderer.frame()

    def close_renderer(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def close(self) -> None:
        self.close_renderer()
