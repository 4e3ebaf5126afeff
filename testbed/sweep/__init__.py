"""Sweeps: grids of worlds, agents, seeds and settings, described in a TOML file, run resumably.

The package has one module per job: :mod:`~testbed.sweep.spec` parses a sweep file into
its cells, :mod:`~testbed.sweep.table` keeps the results table, :mod:`~testbed.sweep.runner`
runs the cells, :mod:`~testbed.sweep.summary` summarizes and plots them.

A sweep file (``becca sweep FILE``; examples in ``examples/sweeps/``)::

    name = "exploration"     # optional, default: the file's stem
    steps = 3000             # steps per run: an integer >= 2, or a list or range of them (swept)
    seeds = 10               # N (seeds 0..N-1), a list of integers >= 0, or a range
    agents = ["becca"]       # agent kinds of becca.baselines.make_agent (default ["becca"])
    record = false           # record each swept run to OUT/logs/*.mcap (default false)
    reference = true         # add the random and expert runs normalized scores need (default true)
    out = "out/sweeps/exploration"   # optional, relative to the current directory; --out overrides

    [[worlds]]               # or simply: worlds = ["grid_1D", "fruit"]
    name = "grid_1D"
    options = { jump_fraction = [0.0, 0.1] }      # world options (worlds.make)

    [config]                 # becca.Config overrides, for the becca agent only
    exploration = { start = 0.05, stop = 0.4, num = 8 }
    learner = ["general", "paper"]

A list or a range is swept; any other value is fixed. A range is ``{start, stop, step}``
(``start, start + step, ...`` while short of ``stop``, like Python's ``range``; ``step``
defaults to 1 between integers) or
``{start, stop, num}`` (``num >= 2`` evenly spaced values from ``start`` to ``stop``
inclusive; add ``log = true`` for log spacing). Ranges of integers give integers; other
values are rounded to 12 significant digits (0.3, not 0.30000000000000004). An
option whose value is itself a list is written as a list of one list: ``[[1, 2]]``.

A *cell* is one run: a world with one combination of its options, one agent (for
BECCA, one combination of the config overrides), one seed, one step count. Each cell
is keyed by a hash of exactly those settings (:attr:`Cell.key`). Besides the cells the
file asks for, the sweep adds a random and an expert run of every world, option
combination, step count and seed (when the world has an expert), unless the file asks
for those agents itself; a cell's normalized score is
``(last-half reward - random) / (expert - random)`` against them
(:func:`testbed.bench.normalized_scores`).

:func:`run` runs the cells not already finished, on a local process pool
(:func:`testbed.pool.run_cells`) or as Ray tasks (:func:`testbed.pool.run_ray`), and keeps in ``OUT/``:

- ``results.csv``: one row per cell (:data:`HEAD_COLUMNS`, one ``opt.NAME`` column per
  world option and one ``cfg.NAME`` per config override, :data:`TAIL_COLUMNS`). Each
  cell's row is appended and flushed to disk as it ends, so a Ctrl-C or a crash keeps
  every finished cell; normalized scores are filled in when the sweep ends, by
  rewriting the file through a temporary file and ``os.replace``. A rerun skips the
  cells whose key has a row without an error, and reruns the failed ones. The key
  leaves out the code: after changing the agent, rerun into a new ``OUT`` to start
  over (each row names the ``revision`` it ran at).
- ``summary.png``: the score against each swept setting, spread over seeds.
- ``sweep.json``: what was run, when, where, from which file and revision.
- ``logs/``: one MCAP file per swept cell (not the reference runs) when ``record = true``.

The scores of a row: ``last_half_mean`` (mean reward per step over the second half of
the run), ``mean`` (over the whole run), ``final`` (over its last tenth) and
``normalized``; ``ms_per_step`` is the median wall-clock time of a step, agent and world
(:func:`testbed.cell.run_cell`), ``wall_seconds`` and ``cpu_seconds`` what the whole cell
took (building the world and agent included); ``stats`` the agent's counts (groups,
features, pairs).
"""

from .runner import BACKENDS, LOGS, META, PLOT, TABLE, SweepResult, default_out, run
from .spec import (
    MAX_CELLS,
    RANGE_KEYS,
    TOP_KEYS,
    WORLD_KEYS,
    Cell,
    Sweep,
    SweepFileError,
    load,
    parse,
)
from .summary import plot_summary, summary_markdown, summary_rows, swept_settings
from .table import (
    FINAL_FRACTION,
    FLOAT_COLUMNS,
    HEAD_COLUMNS,
    TAIL_COLUMNS,
    TIMING_COLUMNS,
    _Table,  # noqa: F401  (tests patch its methods)
    normalize,
    read_table,
)

__all__ = [
    "BACKENDS", "Cell", "FINAL_FRACTION", "FLOAT_COLUMNS", "HEAD_COLUMNS", "LOGS", "MAX_CELLS", "META", "PLOT",
    "RANGE_KEYS", "TABLE", "TAIL_COLUMNS", "TIMING_COLUMNS", "TOP_KEYS", "WORLD_KEYS", "Sweep", "SweepFileError",
    "SweepResult", "default_out", "load", "normalize", "parse", "plot_summary", "read_table", "run",
    "summary_markdown", "summary_rows", "swept_settings",
]  # fmt: skip
