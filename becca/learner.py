"""The model-based reinforcement learner: Algorithm 2 of the paper.

Each step it attends to the most active feature, decays working memory and adds
the attended feature, updates its model of cause-effect transition pairs (cause:
the previous action with the previous working memory; effect: the attended
feature), predicts from the model what follows the current working memory,
selects the action whose predicted outcome is most rewarding (or, on a fraction
alpha of steps, a random one), and updates the reward map.

=========  ====================================================  ===============================
paper      Algorithm 2                                           here
=========  ====================================================  ===============================
1          attended feature = max(feature activity)              :meth:`attend`
2          decay working memory, add the attended feature        :meth:`update_working_memory`
(3.0)      (not in the paper) which inputs matter                :meth:`update_relevance`
3.1        cause = normalize(previous action + working memory)   :meth:`_cause`
3.2-3.7    effect, matches, new pair or count + 1                :meth:`update_model`
                                                                 (:meth:`_update_model_relevant`)
4.1-4.3    weighted effects, expected effect                     :meth:`select_by_pair`
                                                                 (value planner:
                                                                 :meth:`predict_values`,
                                                                 :meth:`_coarse_values`)
5.1-5.2    expected reward, the action of the best pair          :meth:`select_by_pair`,
                                                                 :meth:`greedy`
(5.2+)     (not in the paper) learn the values: the pairs'       :meth:`bootstrap_value`,
           and the coarse-coded value's                          :meth:`update_value`,
                                                                 :meth:`becca.coarse_value.
                                                                 CoarseValue.update`
5.3        random exploration on a fraction alpha of steps       :meth:`explore`
6          update the reward map                                 :meth:`update_reward_map`
=========  ====================================================  ===============================

With ``Config.context="relevant"`` (the default) the context of a cause is working memory
weighted by each input's relevance (:mod:`becca.relevance`) and taken about each input's
mean; ``Config.paper()`` compares whole working memories, as the paper does. With
``Config.coarse_weight`` > 0 (the default) each action's value also draws on a coarse-coded
value (:mod:`becca.coarse_value`), which generalizes across contexts, and exploration is an
optimism bonus that fades with the action's experience near the present context. With
``Config.effect_lookahead`` > 0 (the default) each pair also keeps the change of predicted
reward its transitions brought (:meth:`learn_reward_effect`), and the choice adds it for as
long as a predicted reward has been seen to last (:meth:`_lookahead_of`,
``Config.reward_persistence``): the paper's step 5.1, the reward of a pair's effect, taken as
a change. With ``Config.conjunction_effect`` > 0 (the default) a second estimate of that
change joins the pairs': a linear model over sparse conjunctions of the context's most active
inputs (:mod:`becca.conjunctions`), which generalizes where the best move depends on several
inputs at once.

Actions are discrete: index ``a`` in 0..n_actions-1 is the one-hot action vector
``e_a``; ``IDLE`` (-1) is the all-zeros vector (no action).
"""

from __future__ import annotations

import numpy as np

from .coarse_value import CoarseValue
from .conjunctions import ConjunctionEffect
from .config import Config
from .relevance import Relevance

IDLE = -1
_INITIAL_CAPACITY = 256

# Rates of the lookahead's learning (Config.effect_lookahead): a pair's reward effect is the mean
# of its transitions' changes of r_hat while it has few (rate 1 / count), then a running mean at
# EFFECT_RATE, so that it follows r_hat as r_hat is learned; an action's one-time reward is a
# running mean over about the last hundred times it was taken.
EFFECT_RATE = 0.05
ONE_TIME_RATE = 0.01


def uses_coarse_value(config: Config, n_primitive: int) -> bool:
    """Whether a learner with ``config`` and ``n_primitive`` observation inputs keeps a
    coarse-coded value: ``coarse_weight`` > 0 with the value planner, relevant contexts and
    threshold prediction."""
    return config.has_coarse_value() and n_primitive > 0


class ReinforcementLearner:
    """Learns cause-effect pairs over features and chooses actions from them.

    Args:
        n_features: the most features it will be given (the length of the largest
            feature vector passed to :meth:`step`); vectors may grow up to it.
        n_actions: number of discrete actions.
        config: see :class:`becca.Config`.
        rng: the generator for exploration and tie-breaking.
    """

    def __init__(
        self,
        n_features: int,
        n_actions: int,
        config: Config | None = None,
        rng: np.random.Generator | None = None,
    ) -> None:
        self.config = config or Config()
        self.rng = rng if rng is not None else np.random.default_rng()
        self.n_features = int(n_features)
        self.n_actions = int(n_actions)
        self.working_memory = np.zeros(self.n_features)
        self.reward_map = np.zeros(self.n_features)
        self.attended: int | None = None
        self.width = 0  # length of the feature vectors seen so far; arrays beyond it stay zero
        # The model: one entry per cause-effect pair. The cause is stored normalized, split into
        # its action part (a weight on the one-hot action, 0 for IDLE) and its working-memory part
        # (``cause_working_memory``, one column per pair).
        self.n_pairs = 0
        self._allocate(_INITIAL_CAPACITY)
        # What the previous step left for this one.
        self.previous_action = IDLE
        self.previous_working_memory = np.zeros(self.n_features)
        self.has_previous = False
        self.last_pair: int | None = None
        self.action_values = np.zeros(self.n_actions + 1)  # by action index + 1 (IDLE first)
        # Relevance-weighted contexts (context="relevant"): each input's weight, the features of
        # the previous step (for the relevance tests), and each pair's norm under the weights.
        c = self.config
        self.relevant = c.context == "relevant"
        self.relevance = Relevance(
            self.n_features,
            self.n_actions + 1,
            c.relevance_z,
            c.relevance_rate,
            c.relevance_interval,
            c.relevance_predictive_z,
            c.relevance_predictive,
        )
        self.context_weights = (
            np.zeros(self.n_features) if self.relevant else np.ones(self.n_features)
        )
        self.previous_features = np.zeros(self.n_features)
        self.n_primitive = 0  # the first inputs are observation elements (set by the agent)
        self.context_center = np.zeros(self.n_features)  # m: contexts are compared about it
        self._centre_spread = 0.0
        # The inputs that weigh in a context (nonzero weight) and the causes' rows of those
        # inputs, one contiguous row each (``weighted_rows``, ``weighted_causes``), so that a
        # step's similarity reads them without gathering; copied again when the weights change.
        self._copy_weighted_rows()
        self.coarse: CoarseValue | None = None  # made by set_primitive when coarse_weight > 0
        # The lookahead's conjunction model (Config.conjunction_effect > 0, with the coarse value)
        # and the code of the present context (None until made: r_hat untrusted, or a load).
        self.conjunctions: ConjunctionEffect | None = None
        self._conjunction_code: tuple[np.ndarray, np.ndarray] | None = None
        self._phi = self._previous_phi = None
        self._near = np.zeros(self.n_actions + 1)
        self._bonus = np.zeros(self.n_actions + 1)  # the part of action_values that is optimism
        self._lookahead = np.zeros(self.n_actions + 1)  # the part that is the pairs' lookahead
        # Per action slot, the mean reward beyond r_hat that it brings (Config.effect_lookahead).
        self.one_time_reward = np.zeros(self.n_actions + 1)
        # Per slot, the counts of the pairs predicting for it this step (set by _values_of).
        self._pair_weight = np.zeros(self.n_actions + 1)
        self._unit: np.ndarray | None = None  # this step's unit coarse code, for coarse_counts
        # The similarity of this step's context to every pair (predict_values), which the next
        # step's model update needs again: its cause is this context. None once the pairs'
        # causes are measured again (new weights) or the state is loaded.
        self._context_to_pairs: np.ndarray | None = None

    def _allocate(self, capacity: int) -> None:
        n = self.n_pairs
        fields = {
            "cause_action": np.int64,
            "cause_action_weight": np.float64,
            "effect": np.int64,
            "count": np.float64,
            "value": np.float64,
            "reward_effect": np.float64,
            "cause_norm": np.float64,
            "cause_centre": np.float64,
        }
        for name, dtype in fields.items():
            array = np.zeros(capacity, dtype=dtype)
            if hasattr(self, name):
                array[:n] = getattr(self, name)[:n]
            setattr(self, name, array)
        # One column per pair, so that a similarity reads only the rows of the active features.
        causes = np.zeros((self.n_features, capacity), dtype=np.float32)
        if hasattr(self, "cause_working_memory"):
            causes[:, :n] = self.cause_working_memory[:, :n]
        self.cause_working_memory = causes
        self.capacity = capacity
        if hasattr(self, "weighted_rows"):
            self._copy_weighted_rows()

    def step(
        self, features: np.ndarray, reward: float, attendable: np.ndarray | None = None
    ) -> int:
        """Take the feature activity (length <= n_features, in [0, 1]) and reward; return an action index.

        ``attendable`` (bool, same length as ``features``) excludes features from attention.
        Features beyond the length given have no activity; the length may grow between steps.
        """
        self.width = max(self.width, features.size)
        f = np.zeros(self.width)
        f[: features.size] = features
        salient = f
        if attendable is not None:
            salient = f.copy()
            salient[: attendable.size][~attendable] = 0.0
        if self.relevant:
            self.update_relevance(f, reward)
            self.attended = self.attend(salient * (self.context_weights[: self.width] + 1e-3))
        else:
            self.attended = self.attend(salient)
        self.update_working_memory(self.attended, salient)
        self.last_pair = None
        if self.has_previous and self.attended is not None:
            self.last_pair = self.update_model(
                self.previous_action, self.previous_working_memory, self.attended
            )
        if self.config.planner == "pair":
            action = self.explore(self.select_by_pair())
        else:
            if self.coarse is not None:
                self.coarse.see_reward(reward)
                self._phi = self.coarse.code(self.working_memory, self.context_weights)
                if self._previous_phi is not None:
                    self.coarse.learn_reward(self._previous_phi, reward)
                    self.coarse.learn_persistence(self._previous_phi, self._phi)
                    if self.config.effect_lookahead > 0:
                        self.learn_reward_effect(reward)
            self.action_values = self.predict_values()
            action = self.explore(self.greedy(self.action_values))
            # The optimism of the coarse-coded value steers the choice only; the values learned
            # are those of the estimates (bootstrapped optimism would inflate every value).
            estimates = self.action_values - self._bonus
            if self.config.effect_lookahead > 0:
                estimates -= self._lookahead
            if self.last_pair is not None:
                following = self.bootstrap_value(estimates, action, self.config.value_target)
                self.update_value(self.last_pair, reward, following)
            if self.coarse is not None and self._previous_phi is not None:
                following = self.bootstrap_value(estimates, action, self.config.coarse_target)
                target = reward + self.config.discount * following
                self.coarse.update(self._previous_phi, self.previous_action + 1, target)
            self._previous_phi = self._phi
        if self._unit is not None:
            self.coarse.visit(self._unit, action + 1)
        self.update_reward_map(f, reward)
        self.previous_features[: self.width] = f
        self.previous_action = action
        self.previous_working_memory[: self.width] = self.working_memory[: self.width]
        self.has_previous = True
        return action

    # --- Algorithm 2, step by step ----------------------------------------------------------------

    def attend(self, f: np.ndarray) -> int | None:
        """Step 1: the attended feature is the one with max activity; None when nothing is active.

        Ties go to the highest index, which is the most recently made (highest-level)
        feature: the paper leaves ties open.
        """
        if f.size == 0:
            return None
        k = f.size - 1 - int(f[::-1].argmax())
        return k if f[k] > 0 else None

    def update_working_memory(self, attended: int | None, salient: np.ndarray) -> None:
        """Step 2: decay working memory and add the attended feature.

        "Add" takes the larger of the decayed trace and the new activity, which keeps
        working memory in [0, 1] (for a one-hot attended feature it is the same as adding
        and clipping at 1). With ``working_memory_input="active"`` every attendable
        feature's activity is added, not only the attended one.
        """
        self.width = max(self.width, salient.size)
        w = self.working_memory[: self.width]
        w *= 1.0 - self.config.working_memory_decay
        if self.config.working_memory_decay < 1.0:  # at 1 nothing is left to fall below the floor
            w[w < self.config.working_memory_floor] = 0.0
        if self.config.working_memory_input == "active":
            np.maximum(w, salient, out=w)
        elif attended is not None:
            w[attended] = 1.0

    def _cause(self, action: int, working_memory: np.ndarray) -> tuple[float, np.ndarray]:
        """Step 3.1: cause = normalize(action + working memory), as (action weight, working-memory part).

        With ``cause_action="separate"`` the action is kept apart (weight 0) and the
        working memory is normalized on its own.
        """
        acting = 1.0 if action != IDLE and self.config.cause_action == "summed" else 0.0
        norm = np.sqrt(acting + working_memory @ working_memory)
        if norm == 0:
            return 0.0, working_memory.copy()
        return acting / norm, working_memory / norm

    def update_model(self, action: int, working_memory: np.ndarray, effect: int) -> int:
        """Steps 3.1-3.7: add the transition as a new pair, or increment the count of the nearest pair.

        The effect is the attended feature (one-hot, so normalized). Among the pairs
        with this effect (and, with ``cause_action="separate"``, this action), the one
        whose cause is most similar (cosine) to this cause is incremented if the
        similarity reaches ``similarity_threshold``; otherwise a new pair is added.
        Returns the pair's index.
        """
        if self.relevant:
            return self._update_model_relevant(action, working_memory[: self.width], effect)
        action_weight, cause_wm = self._cause(action, working_memory[: self.width])
        n = self.n_pairs
        same_effect = self.effect[:n] == effect
        if self.config.cause_action == "separate":
            same_effect &= self.cause_action[:n] == action
        matches = np.flatnonzero(same_effect)
        if matches.size:
            active = np.flatnonzero(cause_wm)
            similarity = (
                cause_wm[active].astype(np.float32)
                @ self.cause_working_memory[np.ix_(active, matches)]
            )
            same_action = self.cause_action[matches] == action
            similarity = (
                similarity + same_action * self.cause_action_weight[matches] * action_weight
            )
            best = int(np.argmax(similarity))
            if similarity[best] >= self.config.similarity_threshold:
                pair = int(matches[best])
                self.count[pair] += 1
                return pair
        return self._add_pair(action, action_weight, cause_wm, effect)

    def set_primitive(self, n_primitive: int) -> None:
        """Tell the learner that its first ``n_primitive`` inputs are observation elements."""
        self.n_primitive = int(n_primitive)
        c = self.config
        if uses_coarse_value(c, self.n_primitive):
            self.coarse = CoarseValue(
                self.n_primitive,
                self.n_actions + 1,
                c.coarse_rate,
                c.discount,
                c.coarse_trace,
                c.coarse_count_code,
                c.reward_potential,
                c.reward_potential_rate,
                fit_reward=c.effect_lookahead > 0,
                persistence=c.reward_persistence,
                fit_floor=c.reward_fit_floor,
            )
            if c.conjunction_effect > 0:
                self.conjunctions = ConjunctionEffect(
                    self.n_primitive, self.n_actions + 1, baseline=c.conjunction_baseline
                )

    def update_relevance(self, f: np.ndarray, reward: float) -> None:
        """Step 3.0 (``context="relevant"``): test each input's relevance on the transition just
        seen; when the weights are recomputed, each pair's cause is measured again under them."""
        if not self.has_previous:
            return
        self.relevance.update(self.previous_features[: f.size], f, self.previous_action + 1, reward)
        if self.relevance.steps % self.relevance.interval == 0:
            self.context_weights[:] = self.relevance.weights
            self.context_weights[self.n_primitive :] *= self.config.feature_context_weight
            if self.config.context_center:
                self.context_center[:] = self.relevance.mean
            self._refresh_causes()

    def _context_similarity(
        self, context: np.ndarray, pairs: np.ndarray | None = None
    ) -> np.ndarray:
        """Cosine of the weighted ``context`` (a raw working memory) with each pair's weighted cause
        (all pairs, or those in ``pairs``), both taken about the context centre and with the
        constant bias element: sum_i w_i^2 (x_i - m_i)(c_i - m_i) + bias^2, over the norms.

        The sum splits into a part over the weighted inputs (``weighted_rows``) and per-pair
        terms cached by :meth:`_refresh_causes`, so a step reads only the weighted rows."""
        x = context[self.weighted_rows]
        weighted = self._weights2 * x
        across = float(weighted @ self._centre_rows)  # sum w^2 x m
        spread = self._centre_spread  # sum w^2 m^2
        bias2 = self.config.context_bias**2
        norm = np.sqrt(max(float(weighted @ x) - 2.0 * across + spread, 0.0) + bias2)
        columns = slice(0, self.n_pairs) if pairs is None else pairs
        causes = self.weighted_causes[:, columns]
        dot = (weighted.astype(np.float32) @ causes).astype(np.float64)
        dot += spread - across - self.cause_centre[columns] + bias2
        return dot / (norm * self.cause_norm[columns])

    def _copy_weighted_rows(self) -> None:
        """Copy the causes' rows of the weighted inputs into ``weighted_causes`` (none without
        relevance-weighted contexts, which compare whole working memories), with those inputs'
        squared weights and centre."""
        rows = np.flatnonzero(self.context_weights[: self.width] if self.relevant else [])
        self.weighted_rows = rows
        self._weights2 = self.context_weights[rows] ** 2
        self._centre_rows = self.context_center[rows]
        self.weighted_causes = np.zeros((rows.size, self.capacity), dtype=np.float32)
        self.weighted_causes[:, : self.n_pairs] = self.cause_working_memory[rows, : self.n_pairs]

    def _measure_cause(self, pairs: slice | np.ndarray) -> None:
        """Cache, for ``pairs``, sum w^2 m c (``cause_centre``) and the norm of the weighted,
        centred cause with the bias element (``cause_norm``)."""
        weights2 = self._weights2.astype(np.float32)
        causes = self.weighted_causes[:, pairs]
        centre = weights2 * self._centre_rows.astype(np.float32)
        self.cause_centre[pairs] = centre @ causes
        square = weights2 @ (causes * causes)
        norm2 = square - 2.0 * self.cause_centre[pairs] + self._centre_spread
        self.cause_norm[pairs] = np.sqrt(np.maximum(norm2, 0.0) + self.config.context_bias**2)

    def _refresh_causes(self) -> None:
        """Measure every pair's cause again under the current weights and centre."""
        self._context_to_pairs = None
        self._copy_weighted_rows()
        width = self.width
        self._centre_spread = float(
            self.context_weights[:width] ** 2 @ self.context_center[:width] ** 2
        )
        if self.n_pairs:
            self._measure_cause(slice(0, self.n_pairs))

    def _update_model_relevant(self, action: int, context: np.ndarray, effect: int) -> int:
        """Steps 3.1-3.7 with relevance-weighted contexts: the nearest pair with this effect and
        this action is incremented when its weighted cause is ``similarity_threshold`` similar;
        otherwise the transition is a new pair, which keeps its raw working memory."""
        n = self.n_pairs
        matches = ((self.effect[:n] == effect) & (self.cause_action[:n] == action)).nonzero()[0]
        if matches.size:
            known, self._context_to_pairs = self._context_to_pairs, None  # used once at most
            if known is not None and known.size == n:
                similarity = known[matches]
            else:
                similarity = self._context_similarity(context, matches)
            best = int(similarity.argmax())
            if similarity[best] >= self.config.similarity_threshold:
                pair = int(matches[best])
                self.count[pair] += 1
                return pair
        pair = self._add_pair(action, 0.0, context, effect)
        self._measure_cause(np.array([pair]))
        return pair

    def _add_pair(
        self, action: int, action_weight: float, cause_wm: np.ndarray, effect: int
    ) -> int:
        if self.n_pairs < self.config.max_pairs:
            if self.n_pairs == self.capacity:
                self._allocate(min(2 * self.capacity, self.config.max_pairs))
            pair = self.n_pairs
            self.n_pairs += 1
        else:  # the model is full: the least-counted pair makes room
            pair = int(np.argmin(self.count[: self.n_pairs]))
        self.cause_action[pair] = action
        self.cause_action_weight[pair] = action_weight
        self.cause_working_memory[:, pair] = 0.0
        self.cause_working_memory[: cause_wm.size, pair] = cause_wm
        self.weighted_causes[:, pair] = self.cause_working_memory[self.weighted_rows, pair]
        self.effect[pair] = effect
        self.count[pair] = 1.0
        self.value[pair] = 0.0
        self.reward_effect[pair] = 0.0
        return pair

    def working_memory_similarity(self) -> np.ndarray:
        """Cosine of each pair's working-memory part of the cause with the current working memory, (n_pairs,)."""
        w = self.working_memory[: self.width]
        active = np.flatnonzero(w)
        if active.size == 0:
            return np.zeros(self.n_pairs)
        causes = self.cause_working_memory
        if active.size * 2 < active[-1]:  # sparse: gather the rows of the few active features
            return (w[active].astype(np.float32) @ causes[active, : self.n_pairs]).astype(
                np.float64
            )
        width = active[-1] + 1
        return (w[:width].astype(np.float32) @ causes[:width, : self.n_pairs]).astype(np.float64)

    def select_by_pair(self) -> int:
        """Steps 4-5 as in the paper: weight each pair by log(count + 1) x similarity(cause, working
        memory), expect from it its effect's reward-map value, and take the action of the pair
        with the highest expected reward. With no pair that matches at all (the paper is
        silent), a random action."""
        n = self.n_pairs
        w = self.working_memory[: self.width]
        norm = np.sqrt(w @ w)
        if n == 0 or norm == 0:
            return self.random_action()
        similarity = self.working_memory_similarity() / norm
        similar = np.flatnonzero(similarity > 0)  # the other pairs weigh nothing
        weight = np.log(self.count[similar] + 1.0) * similarity[similar]
        total = weight.sum()
        if total <= 0:
            return self.random_action()
        if self.config.expected_reward == "per_action":
            return self._select_by_action(similar, weight)
        expected_reward = (
            weight / total * self.reward_map[self.effect[similar]]
        )  # expected effect x reward map
        return int(self.cause_action[similar[int(np.argmax(expected_reward))]])

    def _select_by_action(self, similar: np.ndarray, weight: np.ndarray) -> int:
        """Steps 4.3-5.2 with ``expected_reward="per_action"``: each action's expected effect is
        its pairs' weighted effects normalized to sum to 1; the action whose expected effect
        promises the most reward (reward map) is chosen, ties at random."""
        actions = self.cause_action[similar]
        slot = np.where(actions == IDLE, self.n_actions, actions)  # IDLE in the last slot
        total = np.bincount(slot, weights=weight, minlength=self.n_actions + 1)
        promised = np.bincount(
            slot, weights=weight * self.reward_map[self.effect[similar]], minlength=total.size
        )
        expected = np.full(total.size, -np.inf)
        known = total > 0
        expected[known] = promised[known] / total[known]
        ties = np.flatnonzero(expected >= expected.max() - 1e-12)
        choice = int(ties[0] if ties.size == 1 else self.rng.choice(ties))
        return IDLE if choice == self.n_actions else choice

    def predict_values(self) -> np.ndarray:
        """Steps 4-5.1 for the ``"value"`` planner: the value of each action in the current context.

        A pair predicts for its own action when its whole cause is at least
        ``similarity_threshold`` similar to (that action + current working memory);
        with ``cause_action="separate"``, when its working-memory part is that similar
        to the current working memory.
        An action's value is the count-weighted mean value of its predicting pairs,
        or ``unknown_value`` when none predicts; with the coarse-coded value, see
        :meth:`_coarse_values`. Returns (n_actions + 1,) by index + 1.
        """
        n = self.n_pairs
        values = np.empty(self.n_actions + 1)
        values.fill(self.config.unknown_value)  # np.full's overhead is a microsecond
        if n == 0:
            if self.coarse is not None:
                self._near[:] = 0.0
                return self._values_of(np.zeros(0, dtype=np.int64), values)
            return values
        if self.relevant:
            similarity = self._context_similarity(self.working_memory[: self.width])
            self._context_to_pairs = similarity
            if self.config.prediction == "kernel":
                self._pair_weight[:] = 0.0  # no pair predicts by the threshold here
                return self._kernel_values(similarity)
            predicting = (similarity >= self.config.similarity_threshold).nonzero()[0]
            if self.coarse is not None:
                self._near = self._near_counts(similarity)
            return self._values_of(predicting, values)
        w = self.working_memory[: self.width]
        w_norm2 = float(w @ w)
        threshold = self.config.similarity_threshold
        # Cosine >= threshold, with both sides multiplied by the norm of (action + working memory).
        idle_limit = threshold * np.sqrt(w_norm2) if w_norm2 > 0 else threshold
        if (
            self.config.cause_action == "separate"
        ):  # a cause's action weighs nothing: one limit for all
            limit = idle_limit
        else:
            acting_limit = threshold * np.sqrt(1.0 + w_norm2) - self.cause_action_weight[:n]
            limit = np.where(self.cause_action[:n] != IDLE, acting_limit, idle_limit)
        predicting = np.flatnonzero(self.working_memory_similarity() >= limit)
        return self._values_of(predicting, values)

    def _values_of(self, predicting: np.ndarray, values: np.ndarray) -> np.ndarray:
        """Each action's count-weighted mean value over the ``predicting`` pairs, by index + 1;
        ``values`` holds ``unknown_value`` and is filled where an action has a predicting pair.
        With the coarse value on, it counts as ``coarse_weight`` more pairs' worth."""
        slot = self.cause_action[predicting] + 1
        weight = self.count[predicting]
        total = np.bincount(slot, weights=weight, minlength=self.n_actions + 1)
        self._pair_weight = total
        weighted = np.bincount(
            slot, weights=weight * self.value[predicting], minlength=self.n_actions + 1
        )
        if self.coarse is not None:
            self._coarse_values(total, weighted, values)
            if self.config.effect_lookahead > 0:
                values += self._lookahead_of(slot, weight, predicting, total)
            return values
        known = total > 0
        values[known] = weighted[known] / total[known]
        return values

    def _coarse_values(
        self, total: np.ndarray, weighted: np.ndarray, values: np.ndarray
    ) -> np.ndarray:
        """Each action's value with the coarse-coded value (``coarse_weight`` > 0), into ``values``.

        The estimate blends the predicting pairs' count-weighted values (``weighted`` over
        ``total``) with the coarse value q(a), counted as ``coarse_weight`` pairs:
        (sum count v + k q(a)) / (sum count + k). An action no pair predicts is worth q(a),
        not ``unknown_value``. Exploration is an optimism bonus, unknown_value / (1 + n(a))^p
        (p is ``optimism_power``), with n(a) the counts of the action's pairs near the context
        (:meth:`_near_counts`) or, with ``coarse_counts``, the larger of those and the action's
        pseudo-count in the coarse code (:meth:`becca.coarse_value.CoarseValue.counts`): an
        action never tried near here is worth trying, and the bonus fades as experience near
        the context grows, whether or not a pair matches it exactly. The bonus is kept in ``_bonus`` so that
        learning can leave it out."""
        q = self.coarse.values(self._phi)
        k = self.config.coarse_weight
        near = self._near
        if self.config.coarse_counts:
            self._unit = self.coarse.unit_code(self._phi)
            near = np.maximum(near, self.coarse.counts(self._unit))
        self._bonus[:] = self.config.unknown_value / (1.0 + near) ** self.config.optimism_power
        values[:] = (weighted + k * q) / (total + k) + self._bonus
        return values

    def _near_pairs(self, similarity: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The pairs near the context: their indices, action slots and weights, count x kernel.
        The kernel of a pair's similarity is 1 at or above ``similarity_threshold``, falling
        linearly to 0 at ``kernel_floor``."""
        c = self.config
        floor, top = c.kernel_floor, c.similarity_threshold
        near = (similarity > floor).nonzero()[0]  # the kernel is 0 for the others
        kernel = np.minimum((similarity[near] - floor) / max(top - floor, 1e-9), 1.0)
        return near, self.cause_action[near] + 1, self.count[near] * kernel

    def _near_counts(self, similarity: np.ndarray) -> np.ndarray:
        """Per action slot, the counts of its pairs near the context, each times its kernel."""
        _, slot, weight = self._near_pairs(similarity)
        return np.bincount(slot, weights=weight, minlength=self.n_actions + 1)

    def _kernel_values(self, similarity: np.ndarray) -> np.ndarray:
        """Each action's value from every pair that resembles the context (``prediction="kernel"``).

        A pair weighs its count times a kernel of its similarity (:meth:`_near_pairs`). The value is
        the weighted mean of the pairs' values and of ``unknown_value`` counted
        ``prior_count`` times, so optimism about an action fades as evidence near the
        context grows instead of holding until an exact match exists. Returns
        (n_actions + 1,) by index + 1."""
        c = self.config
        near, slot, weight = self._near_pairs(similarity)
        total = np.bincount(slot, weights=weight, minlength=self.n_actions + 1)
        weighted = np.bincount(
            slot, weights=weight * self.value[near], minlength=self.n_actions + 1
        )
        return (weighted + c.prior_count * c.unknown_value) / (total + c.prior_count)

    def learn_reward_effect(self, reward: float) -> None:
        """The lookahead's learning (``Config.effect_lookahead``), on the transition just seen:
        the pair it was counted in moves its reward effect toward the change of the predicted
        reward r_hat over it (at rate 1 / count, at least ``EFFECT_RATE``), and the action its
        one-time reward toward the reward beyond what r_hat predicted for it (at
        ``ONE_TIME_RATE``); with ``Config.conjunction_effect``, the conjunction model learns
        the same change at the previous context's code, with ``Config.conjunction_hold`` the
        change of holding the action (:meth:`becca.conjunctions.ConjunctionEffect.learn`),
        while r_hat is trusted (the lookahead reads the model only then, and the changes of an
        untrusted r_hat are noise)."""
        before = self.coarse.predicted_reward(self._previous_phi)
        change = self.coarse.predicted_reward(self._phi) - before
        if self.last_pair is not None:
            pair = self.last_pair
            rate = max(1.0 / self.count[pair], EFFECT_RATE)
            self.reward_effect[pair] += rate * (change - self.reward_effect[pair])
        slot = self.previous_action + 1
        self.one_time_reward[slot] += ONE_TIME_RATE * (reward - before - self.one_time_reward[slot])
        if self.conjunctions is not None:
            code, self._conjunction_code = self._conjunction_code, None  # the previous context's
            if self.coarse.fit_figures()[0] > 0.0:  # an untrusted r_hat's changes are not learned
                self._conjunction_code = self.conjunctions.code(self._phi)
                if code is None:  # the previous context was not coded, or the state was loaded
                    code = self.conjunctions.code(self._previous_phi)
                self.conjunctions.learn(
                    code, slot, change, self._conjunction_code, self.config.conjunction_hold
                )

    def _lookahead_of(
        self, slot: np.ndarray, weight: np.ndarray, predicting: np.ndarray, total: np.ndarray
    ) -> np.ndarray:
        """Each action's lookahead, into ``_lookahead``: effect_lookahead x the trust in r_hat
        (R^2 above ``Config.reward_fit_floor``, :meth:`becca.coarse_value.CoarseValue.trust`) x
        (its predicting pairs' count-weighted mean reward effect times how long it lasts (1 /
        (1 - discount x rho), :meth:`becca.coarse_value.CoarseValue.lasting_horizon`), 0 where
        none predicts, plus its one-time reward); all zeros while r_hat is not trusted. The
        ``predicting`` pairs, their action ``slot`` and count ``weight`` come from
        :meth:`_values_of`, with ``total`` their counts per slot. With
        ``Config.lookahead_similarity`` set, the effect is the mean over the pairs at least that
        similar to the context instead (the pooled mean), or with ``Config.lookahead_pool_count``
        the predicting pairs' mean with the pooled mean counted that many transitions as its
        prior. With ``Config.conjunction_effect`` the effect is the pairs' plus that weight x the
        conjunction model's prediction (:mod:`becca.conjunctions`), with
        ``Config.conjunction_coverage`` also x the share of the context its code holds."""
        trust, lasting = self.coarse.fit_figures()
        weight_of_all = self.config.effect_lookahead * trust
        if weight_of_all == 0.0:
            self._lookahead.fill(0.0)
            return self._lookahead
        c = self.config
        if c.lookahead_similarity is None or self._context_to_pairs is None:
            effect = self._effect_sum(slot, weight, predicting) / np.maximum(total, 1.0)
        else:
            near = (self._context_to_pairs >= c.lookahead_similarity).nonzero()[0]
            near_slot, near_weight = self.cause_action[near] + 1, self.count[near]
            near_total = np.bincount(near_slot, weights=near_weight, minlength=total.size)
            effect = self._effect_sum(near_slot, near_weight, near) / np.maximum(near_total, 1.0)
            prior = c.lookahead_pool_count
            if prior is not None:  # the predicting pairs' mean, the pooled one as its prior
                effect_sum = self._effect_sum(slot, weight, predicting)
                effect = (effect_sum + prior * effect) / (total + prior)
        if self.conjunctions is not None:
            if self._conjunction_code is None:  # the first step, before any learning
                self._conjunction_code = self.conjunctions.code(self._phi)
            model_weight = c.conjunction_effect  # not the pairs' count ``weight``
            if c.conjunction_coverage:  # counted as far as the code holds the context
                model_weight *= self.conjunctions.coverage(self._phi)
            effect += model_weight * self.conjunctions.predict(self._conjunction_code)
        self._lookahead[:] = weight_of_all * (effect * lasting + self.one_time_reward)
        return self._lookahead

    def _effect_sum(self, slot: np.ndarray, weight: np.ndarray, pairs: np.ndarray) -> np.ndarray:
        """Per action slot, the ``weight``-weighted sum of the ``pairs``' reward effects (a
        slot's total weight is 0 or a count >= 1, so its mean is this / max(total, 1))."""
        effect = weight * self.reward_effect[pairs]
        return np.bincount(slot, weights=effect, minlength=self.n_actions + 1)

    def bootstrap_value(self, estimates: np.ndarray, action: int, target: str) -> float:
        """What the present context is worth to a temporal-difference target of the last step:
        the highest of the action ``estimates`` (one per slot, IDLE first) for ``target``
        ``"best"`` (Q-learning), the estimate of the ``action`` just chosen for ``"chosen"``
        (SARSA), and for ``"chosen_known"`` the chosen action's estimate where pairs predict
        for it in this context (:meth:`predict_values`), the highest elsewhere; see
        ``Config.value_target``."""
        slot = action + 1
        if target == "chosen" or (target == "chosen_known" and self._pair_weight[slot] > 0):
            return float(estimates[slot])
        return max(estimates.tolist())

    def update_value(self, pair: int, reward: float, following: float) -> None:
        """Temporal-difference update of the pair just observed: toward reward + discount x
        ``following``, the worth of the context that followed (:meth:`bootstrap_value`)."""
        target = reward + self.config.discount * following
        if self.count[pair] == 1.0:
            self.value[pair] = target
        else:
            self.value[pair] += self.config.value_rate * (target - self.value[pair])

    def greedy(self, action_values: np.ndarray) -> int:
        """Step 5.2: the action with the highest value (ties broken at random); IDLE only if allowed."""
        values = (action_values if self.config.idle_action else action_values[1:]).tolist()
        best = max(values) - 1e-12
        ties = [i for i, value in enumerate(values) if value >= best]  # a few actions: no array
        choice = ties[0] if len(ties) == 1 else int(self.rng.choice(ties))
        return choice - 1 if self.config.idle_action else choice

    def explore(self, action: int) -> int:
        """Step 5.3: on a fraction alpha of steps, replace the action with a random one."""
        if self.rng.random() < self.config.exploration:
            return self.random_action()
        return action

    def random_action(self) -> int:
        """A uniformly random choice among the actions (and IDLE when ``idle_action``)."""
        low = IDLE if self.config.idle_action else 0
        return int(self.rng.integers(low, self.n_actions))

    def update_reward_map(self, f: np.ndarray, reward: float) -> None:
        """Step 6: move each feature's entry of the reward map toward the reward, in proportion to its activity."""
        r = self.reward_map[: f.size]
        r += self.config.reward_rate * f * (reward - r)

    # --- Saving -----------------------------------------------------------------------------------

    _PAIR_FIELDS = (
        "cause_action",
        "cause_action_weight",
        "effect",
        "count",
        "value",
        "reward_effect",
        "cause_norm",
        "cause_centre",
    )

    def state_arrays(self) -> dict[str, np.ndarray]:
        n = self.n_pairs
        arrays = {name: getattr(self, name)[:n] for name in self._PAIR_FIELDS}
        arrays["cause_working_memory"] = self.cause_working_memory[
            :, :n
        ].T  # saved one row per pair
        arrays.update(
            working_memory=self.working_memory,
            reward_map=self.reward_map,
            previous_working_memory=self.previous_working_memory,
            action_values=self.action_values,
            context_weights=self.context_weights,
            previous_features=self.previous_features,
            context_center=self.context_center,
            scalars=np.array(
                [
                    self.previous_action,
                    int(self.has_previous),
                    -1 if self.attended is None else self.attended,
                    -1 if self.last_pair is None else self.last_pair,
                    self.width,
                ]
            ),
        )
        arrays.update({f"relevance.{k}": v for k, v in self.relevance.state_arrays().items()})
        # The coarse-coded value (empty arrays when it is off).
        theta, phi, best = np.zeros((0, 0)), np.zeros(0), 0.0
        trace = visits = theta
        if self.coarse is not None:
            theta, trace, best = self.coarse.theta, self.coarse.trace, self.coarse.best_reward
            visits = self.coarse.visits
            phi = self._previous_phi if self._previous_phi is not None else np.zeros(theta.shape[1])
        arrays.update({"coarse.theta": theta, "coarse.trace": trace, "coarse.previous_phi": phi})
        arrays["coarse.visits"] = visits
        arrays["coarse.reward_weights"] = (
            self.coarse.reward_weights if self.coarse is not None else np.zeros(0)
        )
        arrays["coarse.reward_moments"] = (
            self.coarse.reward_moments if self.coarse is not None else np.zeros(3)
        )
        arrays["coarse.persistence_moments"] = (
            self.coarse.persistence_moments if self.coarse is not None else np.zeros(3)
        )
        arrays["coarse.scalars"] = np.array([best, float(self._previous_phi is not None)])
        arrays["one_time_reward"] = self.one_time_reward
        arrays["conjunctions.theta"] = (
            self.conjunctions.theta if self.conjunctions is not None else np.zeros((0, 0))
        )
        return arrays

    def load_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        n = int(arrays["count"].shape[0])
        if n > self.config.max_pairs or arrays["working_memory"].shape != (self.n_features,):
            raise ValueError(
                f"learner state does not fit: {n} pairs, working memory {arrays['working_memory'].shape}"
            )
        self.n_pairs = 0
        self._allocate(max(_INITIAL_CAPACITY, n))
        for name in self._PAIR_FIELDS:
            if name not in arrays:  # a field older files lack (agent.py's _SINCE says which)
                continue
            getattr(self, name)[:n] = arrays[name]
        self.cause_working_memory[:, :n] = np.asarray(arrays["cause_working_memory"]).T
        self.n_pairs = n
        self._context_to_pairs = None
        self.working_memory = np.array(arrays["working_memory"], dtype=np.float64)
        self.reward_map = np.array(arrays["reward_map"], dtype=np.float64)
        self.previous_working_memory = np.array(arrays["previous_working_memory"], dtype=np.float64)
        self.action_values = np.array(arrays["action_values"], dtype=np.float64)
        if "one_time_reward" in arrays:  # file version 11 on
            self.one_time_reward = np.array(arrays["one_time_reward"], dtype=np.float64)
        if self.relevant:  # the state of relevance-weighted contexts (file version 3 on)
            self.context_weights = np.array(arrays["context_weights"], dtype=np.float64)
            self.previous_features = np.array(arrays["previous_features"], dtype=np.float64)
            self.context_center = np.array(arrays["context_center"], dtype=np.float64)
            self._centre_spread = float(self.context_weights**2 @ self.context_center**2)
            self.relevance.load_arrays(
                {k[10:]: v for k, v in arrays.items() if k.startswith("relevance.")}
            )
        if self.coarse is not None:  # file version 4 on
            self.coarse.theta = np.array(arrays["coarse.theta"], dtype=np.float64)
            best_reward, has_phi = (float(v) for v in arrays["coarse.scalars"])
            self.coarse.best_reward = best_reward
            if "coarse.trace" in arrays:  # file version 5 on
                self.coarse.trace = np.array(arrays["coarse.trace"], dtype=np.float64)
            if "coarse.visits" in arrays:  # file version 6 on
                self.coarse.visits = np.array(arrays["coarse.visits"], dtype=np.float64)
            if "coarse.reward_weights" in arrays:  # file version 7 on
                self.coarse.reward_weights = np.array(
                    arrays["coarse.reward_weights"], dtype=np.float64
                )
                self.coarse.reward_moments = np.array(
                    arrays["coarse.reward_moments"], dtype=np.float64
                )
            if "coarse.persistence_moments" in arrays:  # file version 12 on
                self.coarse.persistence_moments = np.array(
                    arrays["coarse.persistence_moments"], dtype=np.float64
                )
            self._previous_phi = (
                np.array(arrays["coarse.previous_phi"], dtype=np.float64) if has_phi else None
            )
        if self.conjunctions is not None and "conjunctions.theta" in arrays:  # version 15 on
            self.conjunctions.theta = np.array(arrays["conjunctions.theta"], dtype=np.float64)
        self._conjunction_code = None
        previous_action, has_previous, attended, last_pair, self.width = (
            int(v) for v in arrays["scalars"]
        )
        self.previous_action, self.has_previous = previous_action, bool(has_previous)
        self.attended = None if attended < 0 else attended
        self.last_pair = None if last_pair < 0 else last_pair
        self._copy_weighted_rows()
