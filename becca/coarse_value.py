"""A coarse-coded value: what the pairs' exact contexts learn, generalized across contexts.

A pair predicts only in contexts similar to its cause, so a continuous state (an arm's
joints, a pole's angle) meets new contexts all the time and learns nothing in one that
helps the next. In the spirit of CMAC and tile coding (Albus; Sutton and Barto,
section 9.5), this value is linear in a coarse code of the context: each relevant input,
and each product of two (the conjunction of two population-code bins, a tile of a
two-dimensional tiling), has one weight per action. Neighbouring states share their
tiles, so what is learned in one carries to the next.

    q(a) = theta[a] . phi(x),   phi(x) = [w x, (w x)_i (w x)_j for i < j, 1]

with x the learner's primitive inputs (the observation elements) in [0, 1] and w their
relevance weights. It learns by the same temporal-difference target as the pairs,
normalized by |phi|^2 (the normalized LMS step), at rate ``coarse_rate``, with
accumulating eligibility traces (TD(lambda), Sutton and Barto, section 12.7; lambda is
``coarse_trace``): each error also moves the codes of earlier steps, decayed by
discount x lambda a step.
The learner blends it into each action's value as ``coarse_weight`` pairs' worth of
evidence (:meth:`becca.general_learner.GeneralLearner._coarse_values`). Its optimism: every
value starts at 0 and rises by (r - r_best) / (1 - discount) whenever a reward r above the
best seen so far (r_best, starting at 0) arrives, the R-max bound with the bound learned.
Values are in reward units (discounted sums of rewards in [-1, 1]).

It also counts experience the way it generalizes value (pseudo-counts in the sense of
Bellemare et al., 2016): each slot keeps the sum of the unit codes of the steps
it was taken in, and its count at a context is that sum's dot product with the context's unit
code, the sum over those steps of the cosine between their code and this one (the constant
element left out, so that codes sharing nothing count nothing). A step at the same code counts
1, a neighbouring one a fraction; the learner's optimism fades with it.

With a reward potential (``potential`` > 0, :attr:`becca.Config.reward_potential`) every
slot's value also holds a part all slots share, the potential of the context,

    q(a) = theta[a] . phi(x) + Phi(x),   Phi(x) = potential x trust x r_hat(x) / (1 - discount)

with r_hat(x) = w . phi(x) the reward predicted to follow the context (normalized LMS on the
reward of the step taken from each code, at ``potential_rate``) and R^2 the fraction of the
reward's variance that prediction explains (running moments, 0 to 1), and the trust the part
of R^2 above ``fit_floor`` (:meth:`CoarseValue.trust`): the worth of holding the reward the
context leads to, trusted as far as it is predictable from what is observed.
The reward is fitted to the context it follows, not to the one it arrives with, because a
world may pay for a transition: CartPole's -1 for a fall arrives with the next episode's
first observation, and fitted to that it would make the balanced start look bad. The
temporal-difference error is that of q, so theta learns what the potential leaves: how each
action differs from the context's worth (in the spirit of potential-based shaping, Ng,
Harada and Russell, 1999, and of a dueling split of value and advantage, Wang et al., 2016,
with the context's part learned from the reward rather than by bootstrapping).

With ``persistence="learned"`` (:attr:`becca.Config.reward_persistence`) the reward is not
taken to be held for ever, but for as long as r_hat has been seen to last: rho, the
regression of the next step's r_hat on this one's (running moments around r_hat's mean mu,
clipped to [0, 1]), says how much of a departure from mu is left a step later, and

    Phi(x) = potential x R^2 x (mu / (1 - discount) + (r_hat(x) - mu) / (1 - discount x rho))

A world that resets after its reward (CartPole's fall) or that a reward is passed through
has a small rho, and the potential is about what the next few steps bring; a reward the
agent can hold (an arm at its target) has rho near 1, and Phi is about the one above.

Products are taken over the first ``MAX_CONJUNCTION_INPUTS`` inputs only (at most
8,128 of them); beyond that the code is the inputs alone.
"""

from __future__ import annotations

import numpy as np

MAX_CONJUNCTION_INPUTS = 128
# Every TRACE_FLUSH_INTERVAL updates the traces' entries below TRACE_FLOOR are set to 0, long
# before decay takes them to the subnormal floats (below 2.2e-308), whose arithmetic is about a
# hundred times slower. So small an entry moves no weight: what it adds is below a weight's
# rounding, so the flush changes no value.
TRACE_FLUSH_INTERVAL = 64
TRACE_FLOOR = 1e-200
# Rate of the running moments of the reward and of its prediction's error (the R^2 of the
# reward potential): about the last thousand steps.
REWARD_FIT_RATE = 1e-3


class CoarseValue:
    """A linear action value over a coarse code (inputs and their pairwise products).

    Args:
        n_inputs: the number of primitive inputs coded.
        n_slots: action slots (the learner's actions and one for idling).
        rate: the normalized step size of the update, in (0, 1].
        discount: the learner's discount; the optimism is the best reward seen / (1 - discount).
        trace: lambda of the eligibility traces, in [0, 1); 0 moves the last code only.
        potential: the weight of the reward potential Phi in every value, in [0, 1]; 0 is off.
        potential_rate: the normalized step size of the reward regression, in (0, 1].
        persistence: how long a predicted reward is taken to last, ``"kept"`` (for ever) or
            ``"learned"`` (as long as r_hat has been seen to last; :meth:`persistence`).
        fit_reward: fit the reward regression r_hat even with the potential off (for the
            learner's lookahead, :attr:`becca.Config.effect_lookahead`).
        fit_floor: the R^2 below which r_hat is not trusted, in [0, 1) (:meth:`trust`).
    """

    def __init__(
        self,
        n_inputs: int,
        n_slots: int,
        rate: float,
        discount: float,
        trace: float = 0.0,
        potential: float = 0.0,
        potential_rate: float = 0.05,
        fit_reward: bool = False,
        persistence: str = "kept",
        fit_floor: float = 0.0,
    ) -> None:
        if persistence not in ("kept", "learned"):
            raise ValueError(f"persistence is {persistence!r}, expected 'kept' or 'learned'")
        self.n_inputs = int(n_inputs)
        self.rate = float(rate)
        crossed = min(self.n_inputs, MAX_CONJUNCTION_INPUTS)
        # The two factors of each pairwise product i < j, row by row of the upper triangle.
        self._first, self._second = np.triu_indices(crossed, 1)
        self.theta = np.zeros((int(n_slots), self.size(self.n_inputs)))
        self._crossed = crossed
        self.discount = float(discount)
        self.horizon = 1.0 / (1.0 - self.discount)
        self.best_reward = 0.0
        self.trace_decay = self.discount * float(trace)
        self.trace = np.zeros_like(self.theta)
        self._scaled_trace = np.zeros_like(self.theta)  # scratch: the step's move of theta
        self._updates = 0
        self.visits = np.zeros_like(self.theta)  # per slot, the sum of its steps' unit codes
        self.potential = float(potential)
        self.fit_floor = float(fit_floor)
        self.potential_rate = float(potential_rate)
        self.fit_reward = bool(fit_reward) or self.potential != 0.0
        self.reward_weights = np.zeros(self.theta.shape[1])  # w of r_hat = w . phi
        self._scaled_code = np.zeros(self.theta.shape[1])  # scratch: the step's move of w
        self._r_hat_memo: list[tuple] = []  # see predicted_reward
        self._fit_memo: tuple | None = None  # see fit_figures
        self._norm_memo: tuple = (None, 0.0)  # see _squared_norm
        # Running mean of the reward, its variance and the prediction's squared error.
        self.reward_moments = np.zeros(3)
        self.learns_persistence = persistence == "learned" and self.fit_reward
        # Running mean of r_hat, its variance and its covariance with the next step's r_hat.
        self.persistence_moments = np.zeros(3)

    def see_reward(self, reward: float) -> None:
        """Raise every value by what a better reward than any before adds to the optimism."""
        if reward > self.best_reward:
            self.theta[:, -1] += (reward - self.best_reward) * self.horizon
            self.best_reward = float(reward)

    @staticmethod
    def size(n_inputs: int) -> int:
        """The length of phi for ``n_inputs`` inputs."""
        crossed = min(int(n_inputs), MAX_CONJUNCTION_INPUTS)
        return int(n_inputs) + crossed * (crossed - 1) // 2 + 1

    def code(self, x: np.ndarray, weights: np.ndarray) -> np.ndarray:
        """phi(x): the weighted inputs, their pairwise products and a constant 1."""
        phi = np.zeros(self.theta.shape[1])
        n = min(x.size, self.n_inputs)
        wx = phi[: self.n_inputs]
        np.multiply(x[:n], weights[:n], out=wx[:n])
        head = wx[: self._crossed]
        np.multiply(head.take(self._first), head.take(self._second), out=phi[self.n_inputs : -1])
        phi[-1] = 1.0
        return phi

    def values(self, phi: np.ndarray) -> np.ndarray:
        """Each action slot's value, (n_slots,): theta[a] . phi, plus the potential."""
        return self.theta @ phi + self.potential_of(phi)

    def learn_reward(self, phi: np.ndarray, reward: float) -> None:
        """Fit r_hat at the code ``phi`` to the ``reward`` of the step taken from it (only with
        the potential on or ``fit_reward``)."""
        if not self.fit_reward:
            return
        error = reward - self.predicted_reward(phi)
        step = np.multiply(phi, self.potential_rate * error, out=self._scaled_code)
        step /= self._squared_norm(phi)
        self.reward_weights += step
        self._r_hat_memo = []
        self._fit_memo = None
        mean, variance, square_error = self.reward_moments.tolist()
        mean += REWARD_FIT_RATE * (reward - mean)
        variance += REWARD_FIT_RATE * ((reward - mean) ** 2 - variance)
        square_error += REWARD_FIT_RATE * (error**2 - square_error)
        self.reward_moments[:] = (mean, variance, square_error)

    def predicted_reward(self, phi: np.ndarray) -> float:
        """r_hat at the code ``phi``: the reward the regression predicts for the next step.

        A step asks for r_hat at its two codes (this step's and the last) up to seven times, so
        the last two answers are kept, by the identity of the code array and of the weights,
        until the weights are updated (codes are never changed in place once made)."""
        for code, weights, r_hat in self._r_hat_memo:
            if code is phi and weights is self.reward_weights:
                return r_hat
        r_hat = float(self.reward_weights @ phi)
        self._r_hat_memo = [*self._r_hat_memo[-1:], (phi, self.reward_weights, r_hat)]
        return r_hat

    def _squared_norm(self, phi: np.ndarray) -> float:
        """phi . phi, kept for the last code asked about (the reward fit and the update of a
        step both divide by it)."""
        if self._norm_memo[0] is not phi:
            self._norm_memo = (phi, float(phi @ phi))
        return self._norm_memo[1]

    def learn_persistence(self, phi: np.ndarray, next_phi: np.ndarray) -> None:
        """Count a step from the code ``phi`` to ``next_phi`` in the moments of r_hat's
        persistence (only with ``persistence="learned"`` and r_hat fitted)."""
        if not self.learns_persistence:
            return
        now, then = self.predicted_reward(phi), self.predicted_reward(next_phi)
        mean, variance, covariance = self.persistence_moments.tolist()
        mean += REWARD_FIT_RATE * (now - mean)
        variance += REWARD_FIT_RATE * ((now - mean) ** 2 - variance)
        covariance += REWARD_FIT_RATE * ((now - mean) * (then - mean) - covariance)
        self.persistence_moments[:] = (mean, variance, covariance)
        self._fit_memo = None

    def fit_figures(self) -> tuple[float, float]:
        """(the trust, the lasting horizon): :meth:`trust` and :meth:`lasting_horizon`, which a
        step reads several times between its updates of the moments, so they are kept until
        the next update (or until the moments' arrays are replaced, as a load does)."""
        memo = self._fit_memo
        if (
            memo is None
            or memo[0] is not self.reward_moments
            or memo[1] is not self.persistence_moments
        ):
            figures = (self.trust(), self.lasting_horizon())
            memo = self._fit_memo = (self.reward_moments, self.persistence_moments, figures)
        return memo[2]

    def persistence(self) -> float:
        """rho: how much of r_hat's departure from its mean is left a step later, the lag-1
        regression of r_hat along the steps taken, clipped to [0, 1]; 1 while r_hat has not
        varied, and always with ``persistence="kept"``."""
        _, variance, covariance = self.persistence_moments.tolist()
        if not self.learns_persistence or variance <= 1e-12:
            return 1.0
        return min(max(covariance / variance, 0.0), 1.0)

    def lasting_horizon(self) -> float:
        """1 / (1 - discount x rho), steps: the discounted time a change of r_hat lasts;
        exactly ``horizon``, 1 / (1 - discount), when it lasts for ever."""
        rho = self.persistence()
        return self.horizon if rho == 1.0 else 1.0 / (1.0 - self.discount * rho)

    def reward_fit(self) -> float:
        """R^2 of the reward prediction: 1 - (its mean squared error) / (the reward's
        variance), clipped to [0, 1]; 0 while the reward has not varied."""
        _, variance, square_error = self.reward_moments.tolist()
        if variance <= 1e-12:
            return 0.0
        return min(max(1.0 - square_error / variance, 0.0), 1.0)

    def trust(self) -> float:
        """How far the potential and the lookahead trust r_hat, in [0, 1]: the part of R^2 above
        ``fit_floor``, (R^2 - floor) / (1 - floor), 0 below it; R^2 itself with no floor."""
        return max(0.0, (self.reward_fit() - self.fit_floor) / (1.0 - self.fit_floor))

    def potential_of(self, phi: np.ndarray) -> float:
        """Phi at the code ``phi``, value units: potential x trust (:meth:`trust`, R^2 with no
        floor) x the worth of the reward r_hat predicts, r_hat / (1 - discount) if it lasts
        for ever, with mean mu and persistence rho mu / (1 - discount) + (r_hat - mu) / (1 -
        discount x rho)."""
        if self.potential == 0.0:
            return 0.0
        trust, lasting = self.fit_figures()
        if trust == 0.0:
            return 0.0
        r_hat = self.predicted_reward(phi)
        if not self.learns_persistence:  # the product in the order of file versions 1-11
            return self.potential * trust * self.horizon * r_hat
        mean = self.persistence_moments[0]
        worth = mean * self.horizon + (r_hat - mean) * lasting
        return self.potential * trust * worth

    def unit_code(self, phi: np.ndarray) -> np.ndarray:
        """The code the pseudo-counts are taken in: phi without its constant element, scaled to
        length 1 (all zeros when nothing is coded)."""
        unit = phi.copy()
        unit[-1] = 0.0
        norm = float(np.sqrt(unit @ unit))
        if norm > 0.0:
            unit /= norm
        return unit

    def counts(self, unit: np.ndarray) -> np.ndarray:
        """Each slot's pseudo-count at the unit code ``unit``: the sum, over the steps it was
        taken in, of the cosine between their code and this one, (n_slots,), >= 0."""
        return self.visits @ unit

    def visit(self, unit: np.ndarray, slot: int) -> None:
        """Count a step that took slot ``slot`` at the unit code ``unit``."""
        self.visits[slot] += unit

    def update(self, phi: np.ndarray, slot: int, target: float) -> None:
        """Move slot ``slot``'s value at ``phi`` toward ``target``, and by the same error the
        codes still in the traces (``trace``: what each earlier step's code and slot still
        share of an error, the normalized codes decayed by discount x lambda a step)."""
        error = target - float(self.theta[slot] @ phi) - self.potential_of(phi)
        step = phi / self._squared_norm(phi)
        if self.trace_decay == 0.0:
            self.theta[slot] += self.rate * error * step
            return
        self.trace *= self.trace_decay
        self.trace[slot] += step
        self._updates += 1
        if self._updates % TRACE_FLUSH_INTERVAL == 0:
            self.trace[np.abs(self.trace) < TRACE_FLOOR] = 0.0
        np.multiply(self.trace, self.rate * error, out=self._scaled_trace)
        self.theta += self._scaled_trace
