"""Every threshold, rate and cap of the BECCA agent, with documented defaults.

The paper (Rohrer, "An Implemented Architecture for Feature Creation and General
Reinforcement Learning") names four thresholds and one rate; here they are fields
named for what they do:

==============  ==============================  =========================================
paper           field                           what it does
==============  ==============================  =========================================
threshold1      ``nucleation_threshold``        correlation that nucleates a new group
threshold2      ``growth_threshold``            mean correlation for an input to join
threshold3      ``novelty_threshold``           cosine distance that makes a new feature
threshold4      ``similarity_threshold``        cause similarity below which a pair is new
alpha           ``exploration``                 fraction of steps with a random action
==============  ==============================  =========================================

Starting points come from the original MATLAB implementation (v0.3.11, see
REFERENCE.md section 2). Where the paper leaves a detail open, the field's
comment says so and what was chosen.

``Config.paper()`` is the algorithm as the paper describes it. The default
``Config()`` keeps the architecture and changes what the benchmark showed to help
(see docs/benchmarks.md, "Agent variants" and "Config defaults"): the learner also sees the raw
observation as primitive features (grouped or not), plans with learned values instead
of the immediate reward of the next feature, holds the present alone in working memory,
keeps a cause's action apart from its working memory, estimates correlations faster, and
makes a cause's context of what matters: working memory weighted by each input's relevance
(:mod:`becca.relevance`: do the agent's actions change it, does it predict reward) and
compared about each input's mean (docs/experiments.md).
"""

from __future__ import annotations

import dataclasses
import functools
import typing
from dataclasses import dataclass
from typing import Any, Literal


@dataclass(frozen=True)
class Config:
    """Configuration of :class:`becca.Agent`. Frozen: make variants with :meth:`replace`."""

    # --- Feature creator (Algorithm 1) -----------------------------------------------------------
    correlation_rate: float = 1e-2
    """Update rate of the incremental correlation estimate, per step, in (0, 1].
    The estimate is an exponential moving average with this rate (MATLAB: 1e-3)."""

    correlation_warmup: float = 2.0
    """Groups may nucleate only after ``correlation_warmup / correlation_rate`` steps, so that
    the estimate rests on enough samples (the paper: the estimate "was incremented very
    gradually ... to avoid spurious groupings"). Not in the paper as a number; chosen."""

    nucleation_interval: int = 10
    """Groups are sought every this many steps (the paper: every step). Seeking one costs
    O(ungrouped inputs^2); the estimate moves little in a few steps, so nothing is lost."""

    nucleation_threshold: float = 0.6
    """threshold1: a new group nucleates from the most correlated pair of ungrouped inputs
    when their (Pearson) correlation exceeds this. In [0, 1]. MATLAB's new-group threshold
    was 0.3 with a ten times slower estimate; at the default rate the estimate of a zero
    correlation wanders by about sqrt(rate / 2) = 0.07, so the bar is higher."""

    growth_threshold: float = 0.4
    """threshold2: the group grows by the ungrouped input whose mean correlation with the
    members is highest, while that mean exceeds this. In [0, 1]. Paper leaves it open."""

    novelty_threshold: float = 0.3
    """threshold3: the normalized group input becomes a new feature when its cosine distance
    to every existing feature of the group exceeds this (MATLAB new-feature margin 0.3)."""

    min_feature_size: float = 0.2
    """A group input with a Euclidean norm below this makes no feature (MATLAB new-feature
    min size 0.2): it is too faint to be a pattern."""

    max_group_size: int = 100
    """Cap on the inputs in one group (MATLAB 100)."""

    max_groups: int = 100
    """Cap on the number of groups; none nucleate beyond it."""

    max_features: int = 700
    """Cap on the number of features over all groups (MATLAB 700); none are made beyond it.
    Memory and per-step cost grow with it."""

    feature_activity: Literal["cosine", "dot"] = "cosine"
    """Feature activity: ``"dot"`` is the paper's feature . input; ``"cosine"`` divides by the
    norm of the group input so activity stays in [0, 1] and can be fed back as an input
    (the paper leaves the range open; chosen: cosine in both presets)."""

    # --- Reinforcement learner (Algorithm 2) -----------------------------------------------------
    learner_inputs: Literal["features", "observation+features"] = "observation+features"
    """What the learner attends to: ``"features"`` is the paper (only created features);
    ``"observation+features"`` also treats each observation element as a primitive feature,
    so the agent can act before any group has formed."""

    learner_activity: Literal["winner", "graded"] = "winner"
    """Which feature activity the learner is given: ``"winner"``, the modified activity after
    winner-take-all (the one feature left active in each group, the one fed back), or
    ``"graded"``, every feature's activity before it (feature . input), which changes smoothly
    with the input, so nearby inputs make nearby contexts. The paper's Fig. 2 and 3 send the
    feature activity to the learner and the modified activity back to the feature creator and
    to the reward map; the reward map here always takes the learner's input."""

    attend_action_features: bool = False
    """Whether the learner may attend to features that involve the agent's own previous action
    (directly or through lower features). The paper attends to every feature (True). Such
    features mostly record what the policy did, and attending to them splits each world state
    by the action that led there; with False they are still made and fed back, but attention
    goes to features of the world."""

    attend_grouped_inputs: bool = True
    """Whether the learner may also attend to inputs (observation elements, lower features) that
    belong to a group, when ``attend_action_features`` is False. With False a group's features
    stand for its inputs; but a feature is coarse (inputs within the novelty threshold of it
    look the same to it), so the finer differences the learner needs are lost. Not in the
    paper (which attends to features only); measured in docs/benchmarks.md, "Config defaults"."""

    working_memory_input: Literal["attended", "active"] = "active"
    """What is added to working memory each step: ``"attended"`` is the paper (the one attended
    feature); ``"active"`` adds the activity of every attendable feature, so working memory
    holds conjunctions (size and colour, row and column) that no single feature carries."""

    working_memory_decay: float = 1.0
    """Each step working memory is multiplied by (1 - decay) before the attended feature is
    added (MATLAB working-memory decay 0.4, the paper preset). In [0, 1]; 1 keeps no trace
    of earlier steps, so the context of a cause is the present alone (the value planner
    carries the past forward through learned values). Measured in docs/benchmarks.md,
    "Config defaults"."""

    cause_action: Literal["summed", "separate"] = "separate"
    """How a cause holds its action. ``"summed"`` is the paper: cause = normalize(action +
    working memory), which gives the action a weight of 1 / sqrt(1 + |working memory|^2): with
    ten features active, transitions that differ only in their action are 0.95 similar and
    count as one pair, so the model no longer knows which action did what. ``"separate"``: the
    action is a key of its own (a transition matches only pairs with the same action) and the
    working memory is normalized alone. Not in the paper; measured in docs/benchmarks.md,
    "Config defaults"."""

    working_memory_floor: float = 0.01
    """Working-memory entries that decay below this are set to zero, which keeps working memory
    sparse and the similarity computations cheap. Not in the paper; chosen."""

    context: Literal["working_memory", "relevant"] = "relevant"
    """What a cause's context is made of. ``"working_memory"`` is the paper: the whole working
    memory, every element alike. ``"relevant"``: working memory weighted element by element by
    each input's relevance (:mod:`becca.relevance`: whether the agent's actions change it or it
    predicts reward, by statistical tests on experience), so that inputs that never matter drop
    out of every similarity and of attention. Pairs keep their raw working memory and are
    compared under the current weights, so what was learned follows as relevance is found.
    A cause's action is always kept apart in this mode (as ``cause_action="separate"``)."""

    context_center: bool = True
    """Whether contexts are compared about each input's mean (``context="relevant"``): the
    cosine of the deviations from the mean, a correlation, rather than of the raw values. Raw
    images with their complements are all alike (every pair of views has a cosine near 0.9);
    their deviations tell the views apart."""

    feature_context_weight: float = 0.0
    """A factor on the relevance weight of every created feature in the contexts
    (``context="relevant"``), in [0, 1]: below 1 the observation elements count for more than
    the features made from them; at 0 (the default) a context is made of relevant observation
    elements alone, and created features serve attention's ties, the reward map and the
    hierarchy. Their all-or-nothing winner-take-all activity fragments the contexts of
    continuous views; measured in docs/experiments.md ("how much created features count in a
    context")."""

    prediction: Literal["threshold", "kernel"] = "threshold"
    """How the value planner predicts from the model (``context="relevant"``). ``"threshold"``:
    the pairs whose cause is at least ``similarity_threshold`` similar to the context predict,
    and an action with none is worth ``unknown_value``. ``"kernel"``: every pair more similar
    than ``kernel_floor`` predicts, weighted by its count and by how similar it is, and
    ``unknown_value`` counts as ``prior_count`` pairs, so nearby experience generalizes and
    optimism fades with evidence."""

    kernel_floor: float = 0.5
    """Similarity at or below which a pair says nothing about a context (``prediction="kernel"``;
    and for the optimism bonus of the coarse-coded value, how far "near the context" reaches),
    in [0, 1), below ``similarity_threshold``."""

    prior_count: float = 0.1
    """How many pairs' weight ``unknown_value`` has among the pairs that predict
    (``prediction="kernel"``), > 0."""

    relevance_z: float = 3.0
    """The z-score at which an input starts to count as relevant by the controllability test
    (the agent's actions change it); its weight rises linearly from 0 there to 1 at twice this
    (``context="relevant"``). Higher is stricter. The reward-predictive test has its own bar,
    ``relevance_predictive_z``, the same by default. > 0."""

    relevance_predictive_z: float = 3.0
    """The z-score at which the reward-predictive test (an input, with the action taken, predicts
    the next reward) starts to count; the weight it gives rises from 0 there to 1 at twice this.
    ``relevance_z`` is the controllability test's bar. The predictive test takes the largest of
    one correlation per action, and a sensor that drifts correlates by chance with a reward that
    moves slowly more often than its effective sample size allows, so a higher bar keeps such
    sensors out: 5 takes distracted:tracking (8 drifting sensors) from 0.70 to 0.94 over six
    seeds, but costs arm_camera (0.80 against 0.83 over six seeds) and CartPole (146 steps per
    episode against 222), so it is not the default (docs/experiments.md, "a separate bar for
    the reward-predictive test"). The default is relevance_z's, one bar for
    both tests, as before the field existed (agent files before version 8 load with their
    relevance_z here). > 0."""

    relevance_predictive: Literal["level", "change"] = "level"
    """What the reward-predictive relevance test correlates (``context="relevant"``).
    ``"level"``: an input's value before an action with the reward after it, per action.
    ``"change"``: an input's change over a step with the reward's change over the next, taken
    about its mean after the action, over all steps. This is how econometrics cures spurious
    regression: a sensor that drifts has changes that foretell nothing, so it passes no more
    often than chance however slowly the reward moves. ``"change"`` takes distracted:tracking
    (8 drifting sensors) from 0.76 to 0.90 over six seeds (medians; means 0.70 and 0.73: two
    seeds still fail), and arm_camera keeps its 0.83. But
    CartPole falls from 192 to 159 steps per episode (six seeds), grid_2D from 0.95 to 0.90 and
    reach from 0.19 to 0.13, so the default is the level test (docs/experiments.md, "the
    reward-predictive test on changes", and session 13 for the default's figures on the same
    machine)."""

    relevance_rate: float = 1e-3
    """Smallest update rate of the relevance statistics: they are plain means over the first
    1 / rate samples, then moving averages over about that many. In (0, 1]."""

    relevance_interval: int = 100
    """Steps between recomputations of the relevance weights (``context="relevant"``)."""

    context_bias: float = 0.1
    """Weight of a constant element added to every context (``context="relevant"``), so that
    contexts with nothing relevant in them are alike (cosine 1) rather than undefined. Small
    against an active input's 1. In [0, 1]."""

    coarse_weight: float = 1.0
    """How many pairs' worth of evidence the coarse-coded value counts for in each action's
    value (:mod:`becca.coarse_value`: a value linear in the relevant observation elements and
    their pairwise products, so that what is learned in one context carries to its
    neighbours), >= 0; 0 turns it off (``Config.paper()``, whose planner is ``"pair"``, has
    none). With it on (value planner, ``context="relevant"``, ``prediction="threshold"``) an
    action no pair predicts is worth its coarse value, and exploration is an optimism bonus
    ``unknown_value`` / (1 + the counts of the action's pairs near the context, within
    ``kernel_floor``), left out of what is learned. Measured in docs/experiments.md
    ("a coarse-coded value") and docs/benchmarks.md, "Config defaults"."""

    coarse_rate: float = 0.1
    """Normalized step size of the coarse-coded value's update (a fraction of the error
    removed at the coded context per step), in (0, 1]."""

    coarse_trace: float = 0.7
    """The coarse-coded value's eligibility-trace parameter lambda (TD(lambda), accumulating
    traces), in [0, 1): each update also moves the codes of the earlier steps, each decayed by
    (discount x lambda) a step, so a reward reaches the actions that led to it in one pass.
    0 updates the last context only (file versions 1-4). Measured in docs/experiments.md
    ("eligibility traces for the coarse-coded value")."""

    coarse_counts: bool = True
    """Whether the optimism bonus of the coarse-coded value (``coarse_weight`` > 0) also fades
    with the action's experience counted in the coarse code: n(a) in ``unknown_value`` /
    (1 + n(a)) is the larger of the counts of the action's pairs near the context and its
    pseudo-count there, the sum over the steps it was taken of the cosine between their
    coarse code and this one (:meth:`becca.coarse_value.CoarseValue.counts`). Where contexts
    never repeat exactly (a continuous view, an arm), experience in neighbouring contexts
    then counts, and exploration ends once the neighbourhood is known. False counts the near
    pairs only (file versions 1-5). Measured in docs/experiments.md ("pseudo-counts for the
    optimism")."""

    optimism_power: float = 1.0
    """The power p of the coarse-coded value's optimism bonus, ``unknown_value`` / (1 + n(a))^p
    (``coarse_weight`` > 0; n(a) as in ``coarse_counts``), in (0, 4]. 1 fades the bonus as
    1 / n; below 1 it fades more slowly (0.5 is the 1 / sqrt(n) of UCB-style bonuses), so
    exploration lasts longer where experience is already large. 0.75 is better on the arms
    and on drifting inputs but lowers the grid worlds and stalls some grid_1D_ms seeds, and
    0.5 breaks CartPole, so the default is 1 (docs/experiments.md, "how fast the optimism
    fades" and "optimism_power 0.75 as the default")."""

    coarse_count_code: Literal["code", "conjunctions"] = "code"
    """The code the pseudo-counts of ``coarse_counts`` are taken in. ``"code"``: the whole
    coarse code, inputs and products. ``"conjunctions"``: its pairwise products only (or its
    inputs, where no product is active: a one-hot observation), in which a neighbouring
    context shares about the square of the cosine it shares in the whole code, so experience
    fades the optimism only close to where it was had. Measured in docs/experiments.md
    ("the arms' late exploration"): the conjunctions help arm_camera (100,000 steps,
    3 seeds: 0.862 against 0.835) and cost reach (0.282 against 0.293), CartPole (199 steps
    against 222) and above all dmc:reacher-easy (0.024, below random, against 0.281), so the
    default is the whole code."""

    reward_potential: float = 0.5
    """How much of the coarse-coded value (``coarse_weight`` > 0) is a shared potential, in
    [0, 1]: every action's coarse value is theta[a] . phi plus Phi(context), with Phi =
    reward_potential x trust x r_hat / (1 - discount). r_hat is the reward predicted to
    follow the present context, from its coarse code phi (a linear regression, learned at
    ``reward_potential_rate`` on the reward of the step taken from each context), the trust
    the part of its R^2 (the fraction of the reward's variance it explains, running) above
    ``reward_fit_floor``, and r_hat / (1 - discount) the value of keeping that reward (with
    ``reward_persistence="learned"``, the default, for as long as it has been seen to last).
    The part every action shares (the context's worth) is then learned once, from the
    reward, instead of once per action by temporal differences, and the action weights
    learn only how actions differ from it. Where the reward is not predictable from what is
    observed the trust is 0 and so is Phi. 0 turns it off (file versions 1-6, and the
    default before file version 13). The default, 0.5 with ``effect_lookahead=1`` and
    ``reward_fit_floor=0.3`` (session 21, docs/experiments.md, "the options trusted only
    where r_hat explains the reward"; the tables of docs/benchmarks.md): reach 0.36 at
    50,000 steps against 0.21 with both options off (normalized medians over six seeds),
    CartPole 221 steps per episode over twelve seeds against 268. At 1 it costs
    dmc:reacher-easy a third of its reward (0.169 against 0.291 over twelve seeds, session
    20)."""

    reward_potential_rate: float = 0.05
    """Normalized step size of the reward regression of ``reward_potential``, in (0, 1]."""

    reward_fit_floor: float = 0.3
    """The R^2 of r_hat below which the potential (``reward_potential``) and the lookahead
    (``effect_lookahead``) do not trust it, in [0, 1). Both are weighted by the part of R^2
    above the floor, (R^2 - floor) / (1 - floor), 0 below it; 0 weights them by R^2 itself
    (file versions 1-12). Where r_hat explains little of the reward, steering by it moves
    the choice by what it gets wrong: on CartPole R^2 runs from 0.05 to 0.27 and the two
    options cost a quarter of the episode weighted by R^2 itself (or by its square), while
    on reach, where it is 0.86 to 0.98, they are what learns the world. Measured with
    ``reward_potential=0.5`` and ``effect_lookahead=1`` (docs/experiments.md, "the options
    trusted only where r_hat explains the reward"): CartPole 197 steps per episode (0),
    221 (0.3, twelve seeds) and 285 (0.5, six seeds); reach 0.37, 0.36 and 0.32 (normalized
    medians, six seeds); dmc:reacher-easy a last-half 0.300, 0.286 and 0.239 (twelve
    seeds). 0.3 keeps reach and dmc:reacher-easy and gives CartPole a margin."""

    reward_persistence: Literal["kept", "learned"] = "learned"
    """How long the reward r_hat predicts is taken to last, in the potential
    (``reward_potential``) and the lookahead (``effect_lookahead``); with both off it does
    nothing. ``"kept"``: for ever, a discounted 1 / (1 - discount) steps (file versions 1-11).
    ``"learned"``: as long as r_hat has been seen to last along the steps taken. rho, the
    lag-1 regression of r_hat on itself (running moments, clipped to [0, 1]), is what is left
    of a departure of r_hat from its mean a step later, and the departure is worth
    1 / (1 - discount x rho) steps of it (:meth:`becca.coarse_value.CoarseValue.persistence`).
    Where a reward ends an episode (CartPole's fall, then a reset) rho is about 0.7 and a
    change of r_hat is worth about 2.7 steps; where the agent can hold a reward (reach) rho
    is about 0.98. Measured in docs/experiments.md ("how long a predicted reward lasts"):
    with both options at 1, CartPole 221 steps per episode against 183 with ``"kept"`` (six
    seeds), reach and arm_camera alike, dmc:reacher-easy a last-half 0.151 against 0.200
    (six seeds; both below the options-off default's 0.415 there, and over twelve seeds the
    learned persistence 0.169 against the default's 0.291)."""

    effect_lookahead: float = 1.0
    """Weight of the pairs' lookahead in each choice, in [0, 1]; 0 turns it off (file versions
    1-10, and the default before file version 13). The paper's planner rates a pair by the
    reward of its effect; this rates it by the change of reward its effect brought. Each pair
    also keeps its effect on the reward: the mean change of the predicted reward r_hat (the
    regression of ``reward_potential``, fitted whenever this is on) over the transitions
    counted in it. Each action keeps its one-time reward: the mean of the reward it brings
    beyond what r_hat predicted before it (an energy cost, say). The choice adds
    effect_lookahead x trust (the part of r_hat's R^2 above ``reward_fit_floor``) x (the
    predicting pairs' count-weighted mean effect x how long it lasts + the action's one-time
    reward): a move that has raised the predicted reward is worth that gain for as long as
    it lasts (1 / (1 - discount) steps, or as ``reward_persistence`` learns). Like the
    optimism it steers the choice and is left out of what is learned. Without the coarse
    value (``coarse_weight`` 0, or a planner, context or prediction that has none) it does
    nothing. Measured in docs/experiments.md ("reach: the score comes from holding still",
    "the predicted reward is that of the step a context leads to", "how long a predicted
    reward lasts", "half the potential with the whole lookahead" and "the options trusted
    only where r_hat explains the reward"): with ``reward_potential=0.5`` and the floor
    (the default) reach reaches a last-half reward of 0.484 at 100,000 steps (0.316 with both
    options off; PPO 0.412), arm_camera 0.82 at 50,000 steps (0.87 with both off)."""

    lookahead_similarity: float | None = 0.75
    """The similarity to the context at which a pair's reward effect counts in the lookahead
    (``effect_lookahead``), in (0, 1]; 0.75 by default (session 27); None (every file before version
    14, and the default until session 27) is ``similarity_threshold``, so the lookahead reads the
    pairs that predict. Lower pools the effects of pairs whose contexts are only near this one: more
    transitions behind each action's estimate, from contexts whose best move may differ. Measured in
    docs/experiments.md ("the lookahead pooled over nearer pairs"): on reach at 50,000 steps, six
    seeds, a last-half reward of 0.502 at 0.75 against 0.409 at the default's 0.9 (0.437 at 0.85,
    0.468 at 0.8, 0.401 at 0.7); over twelve seeds 0.447 against 0.407 (normalized medians 0.43 and
    0.36; on seeds 6-11 it is level with the default). At 0.75 CartPole keeps its pole up for a
    median of 169 steps an episode against 203 (three seeds), arm_camera's median falls from 0.82 to
    0.79 and distracted:tracking's last-half reward from 0.920 to 0.825. It is on by default with
    the five options that follow, which keep those worlds (see ``conjunction_coverage``)."""

    lookahead_pool_count: float | None = 3.0
    """With ``lookahead_similarity`` set, how many transitions the pooled pairs' mean reward effect
    counts for as the prior of each action's effect, in (0, 1e6]: the effect is then (the predicting
    pairs' count-weighted sum of effects + lookahead_pool_count x the pooled mean) / (their count +
    lookahead_pool_count), so the predicting pairs' mean where they hold many transitions and the
    pooled mean where they hold few or none (a hierarchical mean). 3 by default (session 27); None
    (every file before version 17, and the default until session 27) takes the pooled mean alone.
    Measured in docs/experiments.md ("the pooled effect as a prior"): on reach at 50,000 steps,
    twelve seeds, 3 with ``conjunction_effect=1``, ``conjunction_hold=0.9`` and
    ``lookahead_similarity=0.75`` gives a normalized median of 0.62 (the pooled mean alone 0.65),
    with CartPole at a median of 200 steps an episode over twelve seeds (the default 239) and
    arm_camera at 0.786 (the default 0.810); that configuration's conjunction model costs arm_camera
    and a contextual bandit, which ``conjunction_baseline`` and ``conjunction_coverage`` restore."""

    conjunction_effect: float = 1.0
    """Weight, in [0, 4], of a second estimate in the lookahead (``effect_lookahead``): each
    action's change of r_hat predicted by a linear model over sparse conjunctions of the context's
    most active inputs (:mod:`becca.conjunctions`: the inputs, their pairs and triples, hashed),
    added to the pairs' effect before it is weighted by how long it lasts. Where the best move
    depends on several inputs at once the pairs' contexts sample that conjunction thinly, and the
    model generalizes over it. 1 by default (session 27); 0 (every file before version 15, and the
    default until session 27) leaves the model out. Measured in docs/experiments.md ("the lookahead
    learned over sparse conjunctions"): on reach at 50,000 steps, twelve seeds, 2 with
    ``lookahead_similarity=0.75`` gives a normalized median of 0.56 (last-half mean 0.553) against
    the default's 0.36 (0.407), and 2 alone 0.48 (0.487); with both, CartPole's median over three
    seeds is 216 steps an episode (the default 203), arm_camera's normalized median 0.80 (0.82) and
    dmc:reacher-easy's mean 0.193 (0.360); the default's other options (``conjunction_hold``,
    ``conjunction_baseline``, ``conjunction_coverage``) keep those worlds. It costs about 75 us a
    step on reach. The model codes and learns only while r_hat is trusted (the lookahead reads it
    only then), so on the 58-input bench stream, where r_hat is not, it costs nothing (276 us
    against the default's 276, session 24)."""

    conjunction_hold: float = 0.9
    """What the conjunction model (``conjunction_effect``) learns an action to be worth, in [0, 1):
    0 (every file before version 16, and the default until session 27), the change of r_hat over one
    step of it; above 0 (0.9 by default), the discounted change over holding it for as long as
    holding it pays, G(x, a) = change + conjunction_hold x max(0, G(x', a))
    (:mod:`becca.conjunctions`). One step of a move can lower r_hat on the way to raising it more:
    an arm turning the long way round to a target behind a joint's limit, which the one-step
    lookahead never starts. Measured in docs/experiments.md ("what holding a move is worth"): on
    reach at 50,000 steps, twelve seeds, 0.9 with ``conjunction_effect=1`` and
    ``lookahead_similarity=0.75`` gives a normalized median of 0.65 (last-half mean 0.613) against
    0.56 for the best configuration without it (``conjunction_effect=2`` with the same pooling) and
    the default's 0.36. That configuration costs the other worlds (three seeds): CartPole's median
    is 175 steps an episode (target 195), arm_camera's last-half 0.770 (target 0.8) and
    dmc:reacher-easy's mean 0.172 (the default 0.360); ``conjunction_baseline`` and
    ``conjunction_coverage`` restore them."""

    conjunction_baseline: bool = True
    """Whether the conjunction model (``conjunction_effect``) learns, beside each action's change of
    r_hat, a baseline change shared by every action, each action's model learning only its excess
    over the baseline (:mod:`becca.conjunctions`; an advantage beside a state's value). Without it
    what follows a context whatever the action is credited to the action taken there: where an agent
    keeps taking a wrong action in a context of low r_hat, r_hat's rise as the next context comes is
    learned as that action's. True by default (session 27); False (every file before version 18)
    keeps one model per action. Measured in docs/experiments.md ("a baseline shared by every
    action"): with ``conjunction_effect=1``, ``conjunction_hold=0.9``, ``lookahead_similarity=0.75``
    and ``lookahead_pool_count=3`` it takes a contextual bandit back to the default's 32 runs solved
    of 40 (29 without it) and arm_camera's twelve-seed median to 0.804 (0.786 without it, the
    default 0.810; 0.825 with ``conjunction_coverage`` too), with reach at a normalized median of
    0.61 over twelve seeds (0.62 without it), CartPole at a median of 232 steps an episode over
    twelve seeds and dmc:reacher-easy at a mean of 0.394 over six (the default then 0.328). Every
    table with it as the default: docs/benchmarks.md."""

    conjunction_coverage: bool = True
    """Whether the conjunction model's prediction (``conjunction_effect``) counts only as far as its
    code holds the context: times the share of the active inputs' activity that the
    ``becca.conjunctions.ACTIVE`` (12) inputs it codes carry, 1 wherever every active input is coded
    (:meth:`becca.conjunctions.ConjunctionEffect.coverage`). Where a view is dense (on arm_camera 53
    of 64 weighted inputs are active) the 12 coded are a small and nearly arbitrary part of it. True
    by default (session 27); False (every file before version 19) counts it whole. Measured in
    docs/experiments.md ("a baseline shared by every action"): with the five options of
    ``conjunction_baseline``'s figures, arm_camera's median over twelve seeds is 0.825 (0.833 on
    seeds 0-2) against 0.804 without it and the default's 0.810; reach, CartPole and the contextual
    bandit, whose active inputs are all coded, are unchanged. Every table with it as the default:
    docs/benchmarks.md."""

    similarity_threshold: float = 0.9
    """threshold4: a cause-effect transition becomes a new pair when its cause's similarity
    to every pair with the same effect is below this (MATLAB model similarity 0.9)."""

    max_pairs: int = 10_000
    """Cap on cause-effect pairs (MATLAB max entries 1e4); when full, the least counted pair
    is replaced."""

    exploration: float = 0.0
    """alpha: fraction of steps on which a random exploratory action replaces the chosen one
    (MATLAB planner exploration 0.2, the paper preset). In [0, 1]. The value planner explores
    without it: an action untried in the present context (or, with the coarse-coded value,
    near it) is worth ``unknown_value`` more, so it gets tried. Measured in docs/benchmarks.md, "Config defaults"."""

    reward_rate: float = 0.1
    """Rate at which the reward map moves toward the reward received, weighted by each
    feature's modified activity (MATLAB model update rate 0.1)."""

    planner: Literal["pair", "value"] = "value"
    """Action selection. ``"pair"`` is the paper: the action of the pair with the highest
    expected reward (prediction weight x reward map of its effect). ``"value"``: each pair
    also learns the discounted value of what follows it (a temporal-difference update), and
    the action whose matching pairs promise the highest count-weighted value is chosen."""

    expected_reward: Literal["per_pair", "per_action"] = "per_pair"
    """How the ``"pair"`` planner reads the paper's steps 4.3-5.2 (expected effect =
    normalize(weighted effects); expected reward = expected effect x reward map; the pair with
    the highest expected reward gives the action). ``"per_pair"``: each pair's weight, divided
    by the total weight of all pairs, times the reward map of its effect; the first pair with
    the highest product gives the action. Dividing every pair by the same total cannot change
    which pair is highest, so in this reading step 4.3 does nothing; and when no pair promises
    any reward the first pair wins every time, so the agent repeats one action. ``"per_action"``
    (the paper preset): the pairs are grouped by the action of their cause, each action's
    weighted effects are normalized to sum to 1 (that action's expected effect, a distribution
    over features), its expected reward is that distribution x the reward map, and the action
    with the highest expected reward is chosen, ties at random. Measured on mural in
    docs/paper.md, "The audit". Ignored by the ``"value"`` planner."""

    discount: float = 0.9
    """Discount of future reward for the ``"value"`` planner, in [0, 1)."""

    value_rate: float = 0.2
    """Rate of the temporal-difference update of pair values (``"value"`` planner)."""

    value_target: Literal["best", "chosen", "chosen_known"] = "chosen_known"
    """What the pairs' temporal-difference targets (``"value"`` planner) take the next context
    to be worth. ``"best"``: the highest of its action estimates (Q-learning, Watkins 1989), the
    value of acting greedily from there. ``"chosen"``: the estimate of the action the agent then
    takes, optimism and all (SARSA, Rummery and Niranjan 1994; Sutton and Barto, section 6.4):
    the value of the policy it follows, exploration included, so that a context where trying
    an action is costly (a pole near its fall) is worth less. ``"chosen_known"``: the chosen
    action's estimate where pairs predict for it in that context (its estimate rests on
    experience there), the highest estimate where none does (it would rest on the coarse value
    alone), so that a step into the unknown keeps the promise of its best action. All read the
    estimates without the optimism bonus. The default is ``"chosen_known"`` (since 2026-12-21;
    ``"best"`` before, and in agent files of versions 1-9). Not in the paper; measured in
    docs/benchmarks.md, "Config defaults", and docs/experiments.md ("the value of the action
    taken next", "the chosen action's value where it is known")."""

    coarse_target: Literal["best", "chosen"] = "best"
    """The choice of ``value_target`` (``"best"`` or ``"chosen"``) for the coarse-coded value's
    targets (``coarse_weight`` > 0)."""

    unknown_value: float = 10.0
    """Value the ``"value"`` planner assumes for an action never tried in the current context.
    The default is optimistic, the largest return possible with rewards <= 1 at the default
    discount (1 / (1 - 0.9)), so every action gets tried in every context it meets. With the
    coarse-coded value on (``coarse_weight`` > 0) it is instead the largest optimism bonus,
    that of an action never tried near the context. Not in the paper; measured in
    docs/benchmarks.md, "Config defaults"."""

    idle_action: bool = True
    """Whether "no action" (all zeros) is one of the agent's choices, beside the one-hot
    actions. The paper's actions are one-hot (False); the default allows idling, which the
    worlds accept and which costs nothing where moving costs energy."""

    def has_coarse_value(self) -> bool:
        """Whether this config asks for a coarse-coded value (:mod:`becca.coarse_value`):
        ``coarse_weight`` > 0 with the value planner, relevant contexts and threshold
        prediction. The learner keeps one when it also has observation inputs to code."""
        return (
            self.coarse_weight > 0
            and self.planner == "value"
            and self.context == "relevant"
            and self.prediction == "threshold"
        )

    def replace(self, **changes: Any) -> "Config":
        """A copy with ``changes`` applied (validated)."""
        return dataclasses.replace(self, **changes)

    @classmethod
    def paper(cls) -> "Config":
        """The algorithm as the paper describes it, with the MATLAB constants.

        Where the text leaves room, the reading that comes closest to the paper's results on
        mural; each reading and what it was measured against: docs/paper.md, "The audit".
        """
        return cls(
            correlation_rate=1e-3,
            correlation_warmup=1.0,
            nucleation_threshold=0.3,
            # threshold2 has no value in the paper or in MATLAB's list; 0.1 makes one group of
            # the view, whose features are bar positions (Fig. 5d), where 0.2 split it into
            # column groups and made twice the paper's 12 features.
            growth_threshold=0.1,
            nucleation_interval=1,
            working_memory_decay=0.4,
            exploration=0.2,
            learner_inputs="features",
            planner="pair",
            expected_reward="per_action",
            attend_action_features=True,
            cause_action="summed",
            working_memory_input="attended",
            idle_action=False,
            context="working_memory",
            reward_potential=0.0,
            effect_lookahead=0.0,
            lookahead_similarity=None,
            lookahead_pool_count=None,
            conjunction_effect=0.0,
            conjunction_hold=0.0,
            conjunction_baseline=False,
            conjunction_coverage=False,
        )

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> "Config":
        """Build from a dict such as :meth:`to_dict` gives; unknown keys are an error."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(values) - names)
        if unknown:
            raise ValueError(f"unknown Config field(s) {unknown}; known fields: {sorted(names)}")
        return cls(**values)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def __post_init__(self) -> None:
        unit = [
            "working_memory_floor",
            "nucleation_threshold",
            "growth_threshold",
            "similarity_threshold",
            "exploration",
            "working_memory_decay",
            "context_bias",
            "feature_context_weight",
        ]
        for name in unit:
            _check_range(name, getattr(self, name), 0.0, 1.0)
        _check_range("novelty_threshold", self.novelty_threshold, 0.0, 2.0)
        for name in [
            "correlation_rate",
            "reward_rate",
            "value_rate",
            "relevance_rate",
            "coarse_rate",
            "reward_potential_rate",
        ]:
            _check_range(name, getattr(self, name), 0.0, 1.0, low_open=True)
        _check_range("discount", self.discount, 0.0, 1.0, high_open=True)
        _check_range("coarse_trace", self.coarse_trace, 0.0, 1.0, high_open=True)
        _check_range("correlation_warmup", self.correlation_warmup, 0.0, 1e6)
        _check_range("min_feature_size", self.min_feature_size, 0.0, 1e6)
        _check_range("unknown_value", self.unknown_value, -1e6, 1e6)
        _check_range("relevance_z", self.relevance_z, 0.0, 1e6, low_open=True)
        _check_range("relevance_predictive_z", self.relevance_predictive_z, 0.0, 1e6, low_open=True)
        _check_range("prior_count", self.prior_count, 0.0, 1e6, low_open=True)
        _check_range("coarse_weight", self.coarse_weight, 0.0, 1e6)
        _check_range("kernel_floor", self.kernel_floor, 0.0, 1.0, high_open=True)
        _check_range("optimism_power", self.optimism_power, 0.0, 4.0, low_open=True)
        _check_range("reward_potential", self.reward_potential, 0.0, 1.0)
        _check_range("effect_lookahead", self.effect_lookahead, 0.0, 1.0)
        _check_range("reward_fit_floor", self.reward_fit_floor, 0.0, 1.0, high_open=True)
        _check_range("conjunction_effect", self.conjunction_effect, 0.0, 4.0)
        _check_range("conjunction_hold", self.conjunction_hold, 0.0, 1.0, high_open=True)
        if self.lookahead_similarity is not None:
            _check_range("lookahead_similarity", self.lookahead_similarity, 0.0, 1.0, low_open=True)
        if self.lookahead_pool_count is not None:
            _check_range("lookahead_pool_count", self.lookahead_pool_count, 0.0, 1e6, low_open=True)
        for name, least in (
            ("max_group_size", 2),
            ("max_groups", 0),
            ("max_features", 0),
            ("max_pairs", 1),
            ("nucleation_interval", 1),
            ("relevance_interval", 1),
        ):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < least:
                raise ValueError(f"Config.{name} must be an integer >= {least}, got {value!r}")
        for name, allowed in choices().items():
            if getattr(self, name) not in allowed:
                raise ValueError(
                    f"Config.{name} must be one of {allowed}, got {getattr(self, name)!r}"
                )
        for name in _fields_of_type(bool):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(
                    f"Config.{name} must be True or False, got {getattr(self, name)!r}"
                )


@functools.cache
def _hints() -> dict[str, Any]:
    """The resolved type of each field of :class:`Config`."""
    return typing.get_type_hints(Config)


def choices() -> dict[str, tuple[str, ...]]:
    """The allowed values of each ``Literal``-typed field of :class:`Config`, read from its type."""
    return {
        name: typing.get_args(hint)
        for name, hint in _hints().items()
        if typing.get_origin(hint) is Literal
    }


def _fields_of_type(kind: type) -> list[str]:
    """The names of the fields of :class:`Config` annotated as ``kind``."""
    return [name for name, hint in _hints().items() if hint is kind]


def _check_range(
    name: str,
    value: Any,
    low: float,
    high: float,
    *,
    low_open: bool = False,
    high_open: bool = False,
) -> None:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    if ok:
        ok = (value > low if low_open else value >= low) and (
            value < high if high_open else value <= high
        )
    if not ok:
        interval = f"{'(' if low_open else '['}{low}, {high}{')' if high_open else ']'}"
        raise ValueError(f"Config.{name} must be a number in {interval}, got {value!r}")
