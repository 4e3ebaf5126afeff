"""What each action does to the predicted reward, learned over sparse conjunctions of the context.

The pairs' lookahead (:mod:`becca.lookahead`) rates an
action by the change of the predicted reward r_hat that its pairs' transitions brought. A pair
holds what followed one context, so where the best move depends on several inputs at once (an
arm: which way a joint should turn depends on both joint angles and on the direction to the
target) the pairs near a context sample that conjunction too thinly. This model learns the
same change for every action slot as a linear function of a sparse code of the context,

    change(a) = psi(x) . theta[:, a]

where psi(x) holds the ``ACTIVE`` most active inputs of x (those above ``ACTIVE_FLOOR``),
the products of each two of them and of each three: the conjunctions of up to three
population-code bins, the cells of a three-dimensional tiling. Each conjunction is hashed to
one of ``BUCKETS`` weights per slot (CMAC's hashing; Sutton and Barto, section 9.5.4), so
the model's size does not grow with the number of inputs. It learns by normalized LMS at
``RATE`` on the change of r_hat over each transition, the same target as a pair's reward
effect. x is the coarse code's weighted inputs (relevance x input, in [0, 1]).

With a hold discount ``hold`` > 0 (``Config.conjunction_hold``) the model learns instead what
holding the action brings, for as long as holding it pays:

    G(x, a) = change + hold x max(0, G(x', a))

where x' is the context the transition led to. This is intra-option learning (Sutton, Precup
and Singh, 1999) of the option "repeat a until repeating it stops paying", from every
transition, whatever the agent did next: a move that first lowers r_hat and later raises it
more (an arm turning the long way round to a target behind a joint's limit) is worth making.

With a baseline (``Config.conjunction_baseline``) each prediction is the sum of two linear
models over the same code, one shared by every action and one per action slot:

    change(a) = psi(x) . (beta + theta[:, a])

beta learns what follows the context whatever the action (toward each transition's target,
from every slot) and theta[:, a] what the action adds to it (toward the target's excess over
beta's prediction), as an advantage is learned beside a state's value (Baird's advantage
updating, 1994; the dueling networks of Wang et al., 2016). Without it, part of what follows a
context is credited to the action taken there: in a contextual bandit the agent keeps taking
a wrong action where r_hat is low, r_hat rises as the next context comes whatever was done,
and that rise is learned as the wrong action's, while the actions not taken keep their stale
estimates. With the baseline the rise is learned by beta, which every action shares.

Where more than ``ACTIVE`` inputs are active (a camera's view and its complements) the code
holds only part of the context, and which part is nearly arbitrary where the inputs are level.
With ``Config.conjunction_coverage`` the model's prediction counts in proportion to the part it
holds: the share of the active inputs' activity that its coded inputs carry (:meth:`coverage`,
1 wherever every active input is coded).

Not in the paper; later BECCA releases learn sparse conjunction features of the same kind
("ziptie"). Measured in docs/experiments.md ("the lookahead learned over sparse conjunctions",
"what holding a move is worth", "a baseline shared by every action").
"""

from __future__ import annotations

import itertools

import numpy as np

# The most active inputs a code is made of, and the activity below which an input is left out.
ACTIVE = 12
ACTIVE_FLOOR = 0.05
# Hashed weights per action slot (2^15): room for the 7,175 conjunctions of up to three of 35
# inputs (reach's) with few collisions.
BUCKETS = 1 << 15
RATE = 0.1
# The hash: a conjunction's exact key (its inputs' indices in base n, below n^3 + n^2 + n, so
# exact in int64 for up to two million inputs) modulo a prime, times a multiplier modulo the
# same prime (Knuth's multiplicative hash; the product stays below 2^40), then modulo BUCKETS.
_PRIME = 1_000_003
_MULTIPLIER = 2654435761 % _PRIME
# For k active inputs, the positions of each two and each three of them.
_PAIRS = [np.triu_indices(k, 1) for k in range(ACTIVE + 1)]
_TRIPLES = [
    np.array(list(itertools.combinations(range(k), 3)), dtype=np.int64).reshape(-1, 3).T
    for k in range(ACTIVE + 1)
]


class ConjunctionEffect:
    """A per-slot linear model of the change of r_hat over the sparse conjunction code psi(x).

    Args:
        n_inputs: the length of the input vectors coded.
        n_slots: action slots (the learner's actions and one for idling).
        baseline: learn beta, the change shared by every slot, beside each slot's own.
    """

    def __init__(self, n_inputs: int, n_slots: int, baseline: bool = False) -> None:
        self.n_inputs = int(n_inputs)
        self.n_slots = int(n_slots)
        # One row per bucket, so that a code's weights for every slot are gathered as rows;
        # with the baseline its column beta is last.
        self.theta = np.zeros((BUCKETS, self.n_slots + int(baseline)))
        self.baseline = bool(baseline)

    def code(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """psi(x) as (bucket indices, values): the active inputs, their pairs, their triples."""
        n = self.n_inputs
        x = x[:n]
        active = np.argpartition(-x, ACTIVE - 1)[:ACTIVE] if n > ACTIVE else np.arange(n)
        active = np.sort(active[x[active] > ACTIVE_FLOOR])
        k = active.size
        level = x[active]
        first, second = _PAIRS[k]
        i, j, m = _TRIPLES[k]
        keys = np.concatenate(
            [
                active,
                n + active[first] * n + active[second],
                n + n * n + (active[i] * n + active[j]) * n + active[m],
            ]
        )
        values = np.concatenate(
            [level, level[first] * level[second], level[i] * level[j] * level[m]]
        )
        return (keys % _PRIME) * _MULTIPLIER % _PRIME % BUCKETS, values

    def coverage(self, x: np.ndarray) -> float:
        """The share, in (0, 1], of the activity of x's inputs above ``ACTIVE_FLOOR`` that the
        ``ACTIVE`` most active of them carry: 1 where every active input is coded (or none is)."""
        active = x[: self.n_inputs]
        active = active[active > ACTIVE_FLOOR]
        if active.size <= ACTIVE:
            return 1.0
        return float(np.partition(active, active.size - ACTIVE)[-ACTIVE:].sum() / active.sum())

    def predict(self, code: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
        """Each slot's predicted change of r_hat at ``code``, (n_slots,); with the baseline,
        beta's prediction plus the slot's."""
        index, values = code
        predicted = values @ self.theta.take(index, axis=0)
        if self.baseline:
            return predicted[:-1] + predicted[-1]
        return predicted

    def learn(
        self,
        code: tuple[np.ndarray, np.ndarray],
        slot: int,
        change: float,
        next_code: tuple[np.ndarray, np.ndarray] | None = None,
        hold: float = 0.0,
    ) -> None:
        """Move ``slot``'s prediction at ``code`` toward ``change`` (normalized LMS at RATE), plus
        ``hold`` x the positive part of its prediction at ``next_code`` (the context the change
        led to) when ``hold`` > 0: the module docstring's G. With the baseline, beta moves toward
        the target and the slot's model toward the target's excess over beta's prediction."""
        index, values = code
        norm2 = float(values @ values)
        if norm2 == 0.0:
            return
        target = change
        if hold > 0.0 and next_code is not None:
            following = next_code[1] @ self.theta[next_code[0], slot]
            if self.baseline:
                following += next_code[1] @ self.theta[next_code[0], -1]
            target += hold * max(0.0, float(following))
        if self.baseline:
            shared = self.theta[index, -1] @ values
            np.add.at(self.theta[:, -1], index, (RATE * (target - shared) / norm2) * values)
            target -= shared
        error = target - self.theta[index, slot] @ values
        np.add.at(self.theta[:, slot], index, (RATE * error / norm2) * values)
