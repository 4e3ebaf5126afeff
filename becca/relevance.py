"""Relevance: which of the learner's inputs matter, found by statistical tests on experience.

The learner's context (the cause of a cause-effect pair, and what predictions are
matched against) is its working memory. Every element of it counts alike in the
paper, so an input that never matters (a coin-flip sensor) multiplies the contexts:
each one halves the chance that a context repeats, and what was learned in one
context teaches nothing in the next. In the spirit of Chapman and Kaelbling's G
algorithm (an input bit is split on only when a statistical test says it matters),
each input here earns a relevance weight in [0, 1] from two tests on the stream:

- **controllable**: the agent's own actions change it. The mean absolute change
  |x_i(t) - x_i(t-1)| conditional on the action taken at t-1 differs between
  actions by more than chance allows (a one-way test of the action's effect).
- **reward-predictive**: together with the action taken, it predicts the reward
  that follows: its correlation with the next reward, per action, is larger than
  chance allows. Two slowly varying series correlate by chance far more often than
  independent samples would (a drifting sensor and a reward that stays high for a
  while), so the samples are counted as n (1 - a b) / (1 + a b), with a and b the
  lag-1 autocorrelations of the input and of the reward (the effective sample size of
  two AR(1) series).

Each test's statistic is a z-score (the effect over its standard error). An input's
weight rises linearly from 0 at the bar (``Config.relevance_z``) to 1 at twice that, the
larger of the two tests' weights. Inputs that never
vary have weight 0. The learner multiplies working memory by these weights before it
compares contexts, so irrelevant inputs drop out of every similarity.

All statistics are moving averages with rate max(1 / n, ``relevance_rate``), where n
counts the samples: plain means at first, then a window of about 1 / rate samples, so
relevance follows a world that drifts. Each step costs O(inputs); the weights are
recomputed every ``relevance_interval`` steps.
"""

from __future__ import annotations

import numpy as np

_MIN_SAMPLES = 10  # an action's statistics take part in a test once it was taken this often


class Relevance:
    """Online tests of each learner input's relevance.

    Args:
        n_inputs: the most inputs it will be given (vectors may grow up to it).
        n_slots: number of action slots (the learner's actions, and one for idling).
        z: the z-score at which the controllability test starts to count (``Config.relevance_z``).
        rate: the smallest update rate of the moving averages (``Config.relevance_rate``).
        interval: steps between recomputations of the weights.
    """

    def __init__(self, n_inputs: int, n_slots: int, z: float, rate: float, interval: int) -> None:
        self.n_inputs, self.n_slots = int(n_inputs), int(n_slots)
        self.z, self.rate, self.interval = float(z), float(rate), int(interval)
        self.steps = 0
        shape = (self.n_slots, self.n_inputs)
        self.count = np.zeros(self.n_slots)  # samples per action slot (capped at 1 / rate)
        self.total = 0.0  # samples over all slots (capped at 1 / rate)
        # The means over all steps, one row each, so that a step moves them in one operation:
        # |x(t) - x(t-1)| and its square (controllability), and x, x^2 and x(t) x(t-1).
        self._moments = np.zeros((self.n_inputs, 5))  # one row per input: [:n] is contiguous
        self.change_all, self.change_square, self.mean, self.square, self.lag = self._moments.T
        self._sample = np.zeros_like(self._moments)  # scratch: this step's values of the moments
        self._views: tuple = (-1,)  # see update
        # Controllability: the change of each input after each action.
        self.change_mean = np.zeros(shape)
        self.reward_moments = np.zeros(4)  # mean r, r^2, r(t) r(t-1), and the last reward
        # Reward prediction: moments of (input before the action, reward after it) per action,
        # likewise stacked.
        self._level_moments = np.zeros(shape + (3,))
        self.input_mean, self.input_square, self.input_reward = np.moveaxis(
            self._level_moments, 2, 0
        )
        self._level_sample = np.zeros((self.n_inputs, 3))  # scratch, as _sample
        self._reward_level = np.zeros((2, self.n_slots))
        self.reward_mean, self.reward_square = self._reward_level
        self.weights = np.zeros(self.n_inputs)
        self.controllable = np.zeros(self.n_inputs)  # last z-scores, for introspection
        self.predictive = np.zeros(self.n_inputs)

    def update(self, previous: np.ndarray, current: np.ndarray, slot: int, reward: float) -> None:
        """Take one transition: inputs ``previous`` at t-1, the action ``slot`` taken then, inputs
        ``current`` at t (both in [0, 1], the same length) and the reward received at t."""
        n = current.size
        count = min(float(self.count[slot]) + 1.0, 1.0 / self.rate)
        self.count[slot] = count
        self.total = min(self.total + 1.0, 1.0 / self.rate)
        rate, rate_all = 1.0 / count, 1.0 / self.total
        if self._views[0] != n:  # views of this step's scratch rows, made again as inputs grow
            sample, level_sample = self._sample[:n], self._level_sample[:n]
            self._views = (n, sample, tuple(sample.T), level_sample, tuple(level_sample.T))
        _, sample, sample_rows, level_sample, level_rows = self._views
        change, change_square, level, square, lag = sample_rows
        np.abs(np.subtract(current, previous, out=change), out=change)
        np.multiply(change, change, out=change_square)
        level[:] = current
        np.multiply(current, current, out=square)
        np.multiply(current, previous, out=lag)
        moments = self._moments[:n]
        moments += rate_all * (sample - moments)
        self.change_mean[slot, :n] += rate * (change - self.change_mean[slot, :n])
        m = self.reward_moments
        before, before_square, before_reward = level_rows  # the level test's moments, per action
        before[:] = previous
        np.multiply(previous, previous, out=before_square)
        np.multiply(previous, reward, out=before_reward)
        moments = self._level_moments[slot, :n]
        moments += rate * (level_sample - moments)
        mean, square = self._reward_level[:, slot].tolist()
        self._reward_level[:, slot] = (
            mean + rate * (reward - mean),
            square + rate * (reward * reward - square),
        )
        r, r2, r_lag, last = m.tolist()
        m[:] = (
            r + rate_all * (reward - r),
            r2 + rate_all * (reward * reward - r2),
            r_lag + rate_all * (reward * last - r_lag),
            reward,
        )
        self.steps += 1
        if self.steps % self.interval == 0:
            self.recompute()

    def recompute(self) -> np.ndarray:
        """The weights from the current statistics, (n_inputs,) in [0, 1]."""
        tested = self.count >= _MIN_SAMPLES
        if not tested.any():
            self.weights[:] = 0.0
            return self.weights
        count = self.count[tested, None]
        # Controllable: the largest difference between an action's mean change and the
        # overall mean change, over its standard error.
        variance = np.maximum(self.change_square - self.change_all**2, 1e-12)
        spread = np.abs(self.change_mean[tested] - self.change_all)
        self.controllable = np.max(spread / np.sqrt(variance / count), axis=0)
        self.predictive = self.level_statistic(tested, count)
        statistic = np.maximum(self.controllable, self.predictive) / self.z
        self.weights = np.clip(statistic - 1.0, 0.0, 1.0)
        return self.weights

    def level_statistic(self, tested: np.ndarray, count: np.ndarray) -> np.ndarray:
        """Per input, the reward-predictive z-score of the level test: the largest correlation of
        the input with the next reward over the ``tested`` actions, times the square root of that
        action's samples (``count``, one row per tested action) counted as in
        :meth:`independence`."""
        input_var = self.input_square[tested] - self.input_mean[tested] ** 2
        reward_var = (self.reward_square - self.reward_mean**2)[tested, None]
        covariance = (
            self.input_reward[tested] - self.input_mean[tested] * self.reward_mean[tested, None]
        )
        scale = np.sqrt(np.maximum(input_var * reward_var, 0.0))
        correlation = np.divide(
            covariance, scale, out=np.zeros_like(covariance), where=scale > 1e-9
        )
        return np.max(np.abs(correlation) * np.sqrt(count * self.independence()), axis=0)

    def independence(self) -> np.ndarray:
        """Per input, the fraction of its samples that count as independent in the reward test:
        (1 - a b) / (1 + a b) for lag-1 autocorrelations a (input) and b (reward), in (0, 1]."""
        variance = self.square - self.mean**2
        a = np.divide(
            self.lag - self.mean**2, variance, out=np.zeros_like(variance), where=variance > 1e-9
        )
        r, r2, r_lag, _ = self.reward_moments
        b = (r_lag - r * r) / (r2 - r * r) if r2 - r * r > 1e-9 else 0.0
        return _ar1_independence(a, b)

    # --- Saving -----------------------------------------------------------------------------------

    _ARRAYS = (
        "count",
        "change_mean",
        "change_all",
        "change_square",
        "mean",
        "square",
        "lag",
        "reward_moments",
        "input_mean",
        "input_square",
        "input_reward",
        "reward_mean",
        "reward_square",
        "weights",
        "controllable",
        "predictive",
    )

    def state_arrays(self) -> dict[str, np.ndarray]:
        arrays = {name: getattr(self, name) for name in self._ARRAYS}
        arrays["scalars"] = np.array([self.steps, self.total])
        return arrays

    def load_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        """Restore :meth:`state_arrays`."""
        for name in self._ARRAYS:
            value = np.asarray(arrays[name], dtype=np.float64)
            if value.shape != getattr(self, name).shape:
                raise ValueError(
                    f"relevance.{name} has shape {value.shape}, expected {getattr(self, name).shape}"
                )
            getattr(self, name)[...] = value  # in place: some are rows of a stacked array
        steps, self.total = (float(v) for v in arrays["scalars"])
        self.steps = int(steps)


def _ar1_independence(a: np.ndarray, b: float) -> np.ndarray:
    """The fraction of samples that count as independent in the correlation of two AR(1) series
    with lag-1 autocorrelations ``a`` and ``b``: (1 - a b) / (1 + a b), a b taken in [0, 0.999]."""
    ab = np.clip(a * b, 0.0, 0.999)
    return (1.0 - ab) / (1.0 + ab)
