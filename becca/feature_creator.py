"""The feature creator: Algorithm 1 of the paper.

Each step it forms its input from what the agent senses and its own previous
modified feature activity, updates an incremental estimate of the correlation
between input elements, nucleates and grows groups of correlated inputs, adds a
feature to a group when the group's input is unlike every feature it has, computes
each feature's activity, and lets the most active feature of each group inhibit
the others (winner-take-all). The modified activity is fed back as input at the
next step, so groups can form over features and make higher-level features.

=========  ====================================================  ===============================
paper      Algorithm 1                                           here
=========  ====================================================  ===============================
1          input = observation ++ previous modified activity     :meth:`FeatureCreator.form_input`
2          update the correlation estimate                       :meth:`~FeatureCreator.update_correlation`
3-9        nucleate a group from the most correlated pair,       :meth:`~FeatureCreator.nucleate_group`
           grow it while the mean correlation is high
10-12      a new feature when the group input is novel           :meth:`~FeatureCreator.create_features`
13-14      feature activity = feature . input                    :meth:`~FeatureCreator.feature_activity`
15         modified activity = winner-take-all                   :meth:`~FeatureCreator.winner_take_all`
=========  ====================================================  ===============================

Features never change once made. State grows with groups and features, within the
caps of :class:`becca.Config`; arrays are allocated once at their caps' size.
"""

from __future__ import annotations

import numpy as np

from .config import Config

# The correlation estimate keeps coactivity "undecayed" and tracks the decay as one
# scalar, so a step costs O(active inputs^2) instead of O(inputs^2). When the scalar
# would leave float32's comfortable range the matrix is rescaled once.
_RESCALE_BELOW = 1e-12


class FeatureCreator:
    """Groups correlated inputs and creates features inside each group.

    Args:
        n_sensed: length of the sensed vector given to :meth:`step` (for the agent:
            observation plus previous action), every element in [0, 1].
        config: thresholds, rates and caps (see :class:`becca.Config`).

    The input at each step is ``sensed ++ previous modified feature activity``;
    input index ``n_sensed + f`` is feature ``f``.
    """

    def __init__(self, n_sensed: int, config: Config | None = None) -> None:
        self.config = config or Config()
        self.n_sensed = int(n_sensed)
        n_max = self.n_sensed + self.config.max_features
        self.n_max_inputs = n_max
        self.steps = 0
        # Incremental correlation estimate: coactivity[i, j] * scale is the moving average of x_i x_j.
        self.coactivity = np.zeros((n_max, n_max), dtype=np.float32)
        self.scale = 1.0
        self.mean = np.zeros(n_max)  # moving average of each input
        # Inputs of the last steps whose outer products are not yet in the coactivity estimate.
        self.pending = np.zeros((self.config.nucleation_interval, n_max), dtype=np.float32)
        self.pending_weight = np.zeros(self.config.nucleation_interval)
        self.n_pending = 0
        self.birth = np.zeros(n_max, dtype=np.int64)  # step at which each input first existed
        # Groups: which group each input belongs to (-1 for none), and each group's members.
        self.input_group = np.full(n_max, -1, dtype=np.int64)
        self.groups: list[np.ndarray] = []
        # Features: unit vectors over the inputs, each nonzero only on its group's members.
        self.features = np.zeros((self.config.max_features, n_max), dtype=np.float32)
        self.feature_group = np.zeros(self.config.max_features, dtype=np.int64)
        # Each feature expressed over the sensed inputs alone, lower features unrolled.
        self.footprint = np.zeros((self.config.max_features, self.n_sensed), dtype=np.float32)
        self.n_features = 0
        self.activity = np.zeros(0)  # feature activity at the last step
        self.modified_activity = np.zeros(0)  # after winner-take-all; fed back as input
        self._by_group_nf = -1  # how many features _by_group's order is for
        self._grouped_key: tuple[int, int] | None = None  # (inputs, groups) of the grouped inputs
        self._projected_key: tuple[int, int] | None = None  # (features, inputs) of _projected
        self.input = np.zeros(self.n_sensed)  # the last input vector

    @property
    def n_groups(self) -> int:
        return len(self.groups)

    @property
    def n_inputs(self) -> int:
        """Current input length: sensed elements plus features made so far."""
        return self.n_sensed + self.n_features

    def step(self, sensed: np.ndarray) -> np.ndarray:
        """Take the sensed vector (n_sensed,), in [0, 1]; return the modified feature activity (n_features,)."""
        x = self.form_input(sensed)
        if self.may_group():
            self.update_correlation(x)
            if self._may_nucleate():
                self.nucleate_group()
        group_norm = self.group_input_norms(x)
        projection, cosine = self.feature_projection(x, group_norm)
        if self.create_features(x, group_norm, cosine):
            projection, cosine = self.feature_projection(x, group_norm)
        self.activity = self.feature_activity(projection, cosine)
        self.modified_activity = self.winner_take_all(self.activity)
        self.steps += 1
        return self.modified_activity

    # --- Algorithm 1, step by step ----------------------------------------------------------------

    def form_input(self, sensed: np.ndarray) -> np.ndarray:
        """Step 1: the input is the sensed vector followed by the previous modified feature activity."""
        x = np.concatenate([np.asarray(sensed, dtype=np.float64), self.modified_activity])
        self.input = x
        return x

    def update_correlation(self, x: np.ndarray) -> None:
        """Step 2: move the estimates of E[x_i] and E[x_i x_j] toward this step's values at ``correlation_rate``.

        From them :meth:`correlation` gives Pearson's correlation of each pair. The
        outer products x x^T wait in a buffer of ``nucleation_interval`` rows and are
        added in one matrix product when groups are next sought: the same sums, a
        fraction of the cost.
        """
        rate = self.config.correlation_rate
        n = x.size
        self.mean[:n] += rate * (x - self.mean[:n])
        self.scale *= 1.0 - rate
        if self.scale < _RESCALE_BELOW:
            self.flush_correlation()
            m = self.n_inputs
            self.coactivity[:m, :m] *= self.scale
            self.scale = 1.0
        k = self.n_pending
        self.pending[k, :n] = x
        self.pending_weight[k] = rate / self.scale
        self.n_pending = k + 1
        if self.n_pending == self.pending.shape[0]:
            self.flush_correlation()

    def flush_correlation(self) -> None:
        """Add the buffered outer products to the coactivity estimate."""
        k, n = self.n_pending, self.n_inputs
        if k == 0:
            return
        rows = self.pending[:k, :n]
        self.coactivity[:n, :n] += (
            rows * self.pending_weight[:k, None].astype(np.float32)
        ).T @ rows
        rows[:] = 0.0
        self.n_pending = 0

    def correlation(self, inputs: np.ndarray) -> np.ndarray:
        """Pearson correlation estimate among ``inputs`` (indices): a square array in [-1, 1], zero diagonal.

        Inputs that hardly vary (standard deviation below 1e-3) have zero correlation with all.
        """
        self.flush_correlation()
        mean = self.mean[inputs].astype(np.float32)
        covariance = self.coactivity[np.ix_(inputs, inputs)]
        covariance *= np.float32(self.scale)
        covariance -= np.outer(mean, mean)
        deviation = np.sqrt(np.maximum(np.diag(covariance), 0.0))
        deviation[deviation < 1e-3] = np.inf
        covariance /= deviation[:, None]
        covariance /= deviation[None, :]
        np.fill_diagonal(covariance, 0.0)
        return covariance

    def may_group(self) -> bool:
        """Whether a group may still nucleate: fewer than ``max_groups`` groups and
        ``max_features`` features. Once either cap is reached none can, the correlation
        estimate is never read again, and step 2 is no longer taken (it stays as it was)."""
        c = self.config
        return self.n_groups < c.max_groups and self.n_features < c.max_features

    def _may_nucleate(self) -> bool:
        return (
            self.steps % self.config.nucleation_interval == 0 and self._warm(self.birth[:1]).any()
        )

    def _warm(self, birth: np.ndarray) -> np.ndarray:
        """Whether inputs born at ``birth`` have been estimated long enough to be grouped."""
        return (
            self.steps + 1 - birth
        ) * self.config.correlation_rate >= self.config.correlation_warmup

    def nucleate_group(self) -> np.ndarray | None:
        """Steps 3-9: nucleate a group from the most correlated ungrouped pair and grow it.

        Only inputs whose correlations have been estimated for ``correlation_warmup /
        correlation_rate`` steps take part: a feature made recently must wait, like the
        sensed inputs at the start, so that noise in a young estimate makes no group.

        A group nucleates when max(correlation) > ``nucleation_threshold``; it then
        grows by the remaining input with the highest mean correlation with the
        members while that mean exceeds ``growth_threshold`` (and the group is below
        ``max_group_size``). Returns the new group's members, or None.
        """
        c = self.config
        n = self.n_inputs
        ungrouped = np.flatnonzero((self.input_group[:n] < 0) & self._warm(self.birth[:n]))
        if ungrouped.size < 2:
            return None
        corr = self.correlation(ungrouped)
        best = int(np.argmax(corr))
        i, j = divmod(best, corr.shape[0])
        if corr[i, j] <= c.nucleation_threshold:
            return None
        members = [i, j]
        total = corr[i] + corr[j]  # summed correlation of each candidate with the members
        available = np.ones(ungrouped.size, dtype=bool)
        available[[i, j]] = False
        while len(members) < c.max_group_size and available.any():
            mean = np.where(available, total / len(members), -np.inf)
            k = int(np.argmax(mean))
            if mean[k] <= c.growth_threshold:
                break
            members.append(k)
            available[k] = False
            total += corr[k]
        group = np.sort(ungrouped[members])
        self.input_group[group] = self.n_groups
        self.groups.append(group)
        return group

    def group_input_norms(self, x: np.ndarray) -> np.ndarray:
        """Euclidean norm of each group's part of the input, shape (n_groups,)."""
        if not self.groups:
            return np.zeros(0)
        key = (x.size, self.n_groups)
        if self._grouped_key != key:  # the grouped inputs change only when a group or input is new
            self._grouped = (self.input_group[: x.size] >= 0).nonzero()[0]
            self._grouped_in = self.input_group[self._grouped]
            self._grouped_key = key
        sums = np.bincount(self._grouped_in, weights=x[self._grouped] ** 2, minlength=key[1])
        return np.sqrt(sums)

    def feature_projection(
        self, x: np.ndarray, group_norm: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Each feature's dot product with the input ``x``, and that over the norm of its
        group's part of ``x`` (``group_norm``): the cosine, as features are unit vectors. Both
        (n_features,); the common part of steps 10 and 13, taken once a step."""
        nf = self.n_features
        if self._projected_key != (nf, x.size):  # a contiguous copy: half the matrix product's time
            self._projected = np.ascontiguousarray(self.features[:nf, : x.size])
            self._projected_key = (nf, x.size)
        projection = (self._projected @ x.astype(np.float32)).astype(np.float64)
        return projection, projection / np.maximum(group_norm[self.feature_group[:nf]], 1e-12)

    def create_features(
        self, x: np.ndarray, group_norm: np.ndarray, cosine: np.ndarray
    ) -> list[int]:
        """Steps 10-12: in each group whose input is unlike all its features, add the normalized input.

        "Unlike" means the minimum cosine distance to the group's features exceeds
        ``novelty_threshold``; inputs fainter than ``min_feature_size`` make none.
        ``cosine`` is each feature's cosine with ``x`` (:meth:`feature_projection`).
        Returns the indices of the new features.
        """
        if not self.groups or self.n_features >= self.config.max_features:
            return []
        n, nf = x.size, self.n_features
        best = np.empty(self.n_groups)
        best.fill(-np.inf)  # np.full's overhead is a microsecond
        if nf:
            order, starts, _, segment_group = self._by_group(nf)
            best[segment_group] = np.maximum.reduceat(cosine[order], starts)
        novel = (group_norm >= self.config.min_feature_size) & (
            1.0 - best > self.config.novelty_threshold
        )
        made = []
        if not novel.any():
            return made
        for g in novel.nonzero()[0]:  # new features are rare events, one per novel group
            if self.n_features >= self.config.max_features:
                break
            members = self.groups[g]
            f = self.n_features
            self.features[f, members] = x[members] / group_norm[g]
            self.feature_group[f] = g
            self.birth[self.n_sensed + f] = (
                self.steps + 1
            )  # as an input, it first appears next step
            lower = self.features[f, self.n_sensed : n]
            self.footprint[f] = (
                self.features[f, : self.n_sensed] + lower @ self.footprint[: n - self.n_sensed]
            )
            self.n_features += 1
            made.append(f)
        return made

    def feature_activity(self, projection: np.ndarray, cosine: np.ndarray) -> np.ndarray:
        """Steps 13-14: feature activity = feature . input divided by the group input's norm
        (``cosine``, from :meth:`feature_projection`), so that activity stays in [0, 1] and can be
        fed back as an input (the paper's feature . input is ``projection``; it leaves the range
        open); negative activity is 0."""
        return np.maximum(cosine, 0.0)

    def winner_take_all(self, activity: np.ndarray) -> np.ndarray:
        """Step 15: in each group only the most active feature keeps its activity (lowest index on ties)."""
        nf = activity.size
        if nf == 0:
            return activity
        order, starts, segment, _ = self._by_group(nf)
        ranked = activity[order]
        most = np.maximum.reduceat(ranked, starts)
        # Within a group's segment the features are in index order: the first at the most wins.
        position = np.where(ranked == most[segment], np.arange(nf), nf)
        winners = order[np.minimum.reduceat(position, starts)]
        modified = np.zeros(nf)
        modified[winners] = activity[winners]
        return modified

    def _by_group(self, nf: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The first ``nf`` features sorted by group, then by index; where each group's segment
        starts in that order; each position's segment; and each segment's group. Kept until a
        feature is made."""
        if self._by_group_nf != nf:
            groups = self.feature_group[:nf]
            order = np.argsort(groups, kind="stable")
            first = np.r_[True, groups[order[1:]] != groups[order[:-1]]]
            starts = np.flatnonzero(first)
            self._by_group_cache = (order, starts, np.cumsum(first) - 1, groups[order[starts]])
            self._by_group_nf = nf
        return self._by_group_cache

    # --- Introspection ----------------------------------------------------------------------------

    def feature_vectors(self) -> np.ndarray:
        """Each feature as a vector over the current inputs, shape (n_features, n_inputs)."""
        return self.features[: self.n_features, : self.n_inputs].astype(np.float64)

    def feature_footprints(self) -> np.ndarray:
        """Each feature expressed over the sensed inputs alone (lower features unrolled through their
        own footprints), shape (n_features, n_sensed): what a feature responds to, for drawing."""
        return self.footprint[: self.n_features].astype(np.float64)

    def feature_level(self) -> np.ndarray:
        """Level of each feature: 1 for features over sensed inputs only, 1 + the highest level of a
        feature among its inputs otherwise. Shape (n_features,)."""
        levels = np.zeros(self.n_features, dtype=np.int64)
        for f in range(self.n_features):  # features refer only to earlier features
            inputs = np.flatnonzero(self.features[f, : self.n_inputs])
            lower = inputs[inputs >= self.n_sensed] - self.n_sensed
            levels[f] = 1 + (levels[lower].max() if lower.size else 0)
        return levels

    # --- Saving -----------------------------------------------------------------------------------

    def state_arrays(self) -> dict[str, np.ndarray]:
        n, nf = self.n_inputs, self.n_features
        return {
            "steps": np.array(self.steps),
            "coactivity": self.coactivity[:n, :n],
            "scale": np.array(self.scale),
            "mean": self.mean[:n],
            "birth": self.birth[:n],
            "pending": self.pending[: self.n_pending, :n],
            "pending_weight": self.pending_weight[: self.n_pending],
            "input_group": self.input_group[:n],
            "group_sizes": np.array([g.size for g in self.groups], dtype=np.int64),
            "features": self.features[:nf, :n],
            "feature_group": self.feature_group[:nf],
            "footprint": self.footprint[:nf],
            "modified_activity": self.modified_activity,
            "activity": self.activity,
            "input": self.input,
        }

    def load_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        nf = int(arrays["features"].shape[0])
        n = self.n_sensed + nf
        if arrays["coactivity"].shape != (n, n) or nf > self.config.max_features:
            raise ValueError(
                f"feature creator state does not fit: {nf} features, coactivity {arrays['coactivity'].shape}"
            )
        self.steps = int(arrays["steps"])
        self.coactivity[:] = 0
        self.coactivity[:n, :n] = arrays["coactivity"]
        self.scale = float(arrays["scale"])
        self.mean[:] = 0
        self.mean[:n] = arrays["mean"]
        self.birth[:] = 0
        self.birth[:n] = arrays["birth"]
        self.n_pending = int(arrays["pending"].shape[0])
        self.pending[:] = 0
        self.pending[: self.n_pending, :n] = arrays["pending"]
        self.pending_weight[: self.n_pending] = arrays["pending_weight"]
        self.input_group[:] = -1
        self.input_group[:n] = arrays["input_group"]
        self.groups = [
            np.flatnonzero(self.input_group[:n] == g) for g in range(arrays["group_sizes"].size)
        ]
        self.features[:] = 0
        self.features[:nf, :n] = arrays["features"]
        self.feature_group[:nf] = arrays["feature_group"]
        self.footprint[:] = 0
        self.footprint[:nf] = arrays["footprint"]
        self.n_features = nf
        self._by_group_nf, self._grouped_key, self._projected_key = -1, None, None
        self.modified_activity = np.array(arrays["modified_activity"], dtype=np.float64)
        self.activity = np.array(arrays["activity"], dtype=np.float64)
        self.input = np.array(arrays["input"], dtype=np.float64)
