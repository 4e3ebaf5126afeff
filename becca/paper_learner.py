"""The paper's reinforcement learner, Algorithm 2 as written (``Config.paper()``).

=========  ====================================================  ===========================
paper      Algorithm 2                                           here
=========  ====================================================  ===========================
1          attended feature = max(feature activity)              :meth:`attend`
2          decay working memory, add the attended feature        :meth:`update_working_memory`
3.1        cause = normalize(previous action + working memory)   :meth:`cause`
3.2-3.7    effect, matches, new pair or count + 1                :meth:`update_model`
4.1-4.3    weighted effects, expected effect                     :meth:`select_by_pair`
5.1-5.2    expected reward, the action of the best pair          :meth:`select_by_pair`
5.3        random exploration on a fraction alpha of steps       :meth:`explore`
6          update the reward map                                 :meth:`update_reward_map`
=========  ====================================================  ===========================

Where the text leaves room (docs/paper.md, "The audit"): steps 4.3-5.2 are read per action
(each action's weighted effects normalized to sum to 1, its expected reward that distribution
times the reward map, the best action chosen, ties at random), and with no pair that matches
at all the action is random.
"""

from __future__ import annotations

import numpy as np

from .learner import IDLE, Learner


class PaperLearner(Learner):
    """Algorithm 2 of the paper: pairs over whole working memories, chosen by the reward map."""

    idle_action = False  # the paper's actions are one-hot

    def step(
        self, features: np.ndarray, reward: float, attendable: np.ndarray | None = None
    ) -> int:
        """Take the feature activity (length <= n_features, in [0, 1]) and reward; return an action
        index. ``attendable`` (bool, same length as ``features``) excludes features from attention."""
        f, salient = self._features(features, attendable)
        self.attended = self.attend(salient)
        self.update_working_memory(self.attended, salient)
        self.last_pair = None
        if self.has_previous and self.attended is not None:
            self.last_pair = self.update_model(
                self.previous_action, self.previous_working_memory, self.attended
            )
        action = self.explore(self.select_by_pair())
        self.update_reward_map(f, reward)
        self._remember(action)
        return action

    def update_working_memory(self, attended: int | None, salient: np.ndarray) -> None:
        """Step 2: decay working memory and add the attended feature (its entry set to 1, which is
        adding and clipping at 1 for a one-hot feature, keeping working memory in [0, 1])."""
        w = self.decay_working_memory(salient.size)
        if attended is not None:
            w[attended] = 1.0

    def cause(self, action: int, working_memory: np.ndarray) -> tuple[float, np.ndarray]:
        """Step 3.1: cause = normalize(action + working memory), as (the one-hot action's weight,
        the working-memory part)."""
        acting = 1.0 if action != IDLE else 0.0
        norm = np.sqrt(acting + working_memory @ working_memory)
        if norm == 0:
            return 0.0, working_memory.copy()
        return acting / norm, working_memory / norm

    def update_model(self, action: int, working_memory: np.ndarray, effect: int) -> int:
        """Steps 3.2-3.7: count the transition in the pair with this effect whose cause is most
        similar (cosine) to this one, if that reaches ``similarity_threshold``; otherwise add it
        as a new pair. Returns the pair's index."""
        model = self.model
        action_weight, cause_wm = self.cause(action, working_memory[: self.width])
        matches = np.flatnonzero(model.effect[: model.n_pairs] == effect)
        if matches.size:
            active = np.flatnonzero(cause_wm)
            similarity = (
                cause_wm[active].astype(np.float32)
                @ model.cause_working_memory[np.ix_(active, matches)]
            )
            same_action = model.cause_action[matches] == action
            similarity = (
                similarity + same_action * model.cause_action_weight[matches] * action_weight
            )
            best = int(np.argmax(similarity))
            if similarity[best] >= self.config.similarity_threshold:
                pair = int(matches[best])
                model.count[pair] += 1
                return pair
        return model.add(action, action_weight, cause_wm, effect)

    def working_memory_similarity(self) -> np.ndarray:
        """Each pair's working-memory part of the cause dotted with the current working memory,
        (n_pairs,)."""
        model = self.model
        w = self.working_memory[: self.width]
        active = np.flatnonzero(w)
        if active.size == 0:
            return np.zeros(model.n_pairs)
        causes = model.cause_working_memory
        if active.size * 2 < active[-1]:  # sparse: gather the rows of the few active features
            return (w[active].astype(np.float32) @ causes[active, : model.n_pairs]).astype(
                np.float64
            )
        width = active[-1] + 1
        return (w[:width].astype(np.float32) @ causes[:width, : model.n_pairs]).astype(np.float64)

    def select_by_pair(self) -> int:
        """Steps 4-5.2: weight each pair by log(count + 1) x similarity(cause, working memory);
        each action's expected effect is its pairs' weighted effects normalized to sum to 1, its
        expected reward that distribution times the reward map, and the action with the highest
        is chosen, ties at random. With no pair that matches at all, a random action."""
        model = self.model
        w = self.working_memory[: self.width]
        norm = np.sqrt(w @ w)
        if model.n_pairs == 0 or norm == 0:
            return self.random_action()
        similarity = self.working_memory_similarity() / norm
        similar = np.flatnonzero(similarity > 0)  # the other pairs weigh nothing
        weight = np.log(model.count[similar] + 1.0) * similarity[similar]
        if weight.sum() <= 0:
            return self.random_action()
        actions = model.cause_action[similar]
        slot = np.where(actions == IDLE, self.n_actions, actions)  # IDLE in the last slot
        total = np.bincount(slot, weights=weight, minlength=self.n_actions + 1)
        promised = np.bincount(
            slot, weights=weight * self.reward_map[model.effect[similar]], minlength=total.size
        )
        expected = np.full(total.size, -np.inf)
        known = total > 0
        expected[known] = promised[known] / total[known]
        ties = np.flatnonzero(expected >= expected.max() - 1e-12)
        choice = int(ties[0] if ties.size == 1 else self.rng.choice(ties))
        return IDLE if choice == self.n_actions else choice
