"""The ``becca`` command line.

    becca worlds                       list the worlds, what they are and where they come from
    becca run WORLD --steps N ...      run one agent in one world, with a progress bar and a summary
    becca bench [--worlds ...] ...     run worlds x agents x seeds in parallel; table, JSON and plot
    becca sweep FILE [--backend ray]   run a sweep file (worlds, agents, seeds, settings); resumable
    becca bsuite IDS|quick|full        bsuite ids x agents x seeds, scored by bsuite; resumable
    becca new-world NAME [--from T]    write a new world (module, MJCF scene, test) that runs out of the box
    becca check-world WORLD            check a world's shapes, ranges, determinism, expert and step cost
    becca replay LOG --video OUT.mp4   render a recorded run (MCAP) to a video
    becca report LOG [--out PNG]       plot a recorded run (MCAP)
    becca export LOG --minari NAME     write a log (or a directory of logs) as a Minari dataset

Mistakes on the command line (an unknown world, a bad option, a missing file) print
one line to stderr and exit with status 2; every output path is checked before the
first step. ``becca run --json`` and ``becca check-world --json`` print one JSON object
instead of the text summary, for scripts. When stdout is a pipe whose reader has gone
(``becca run ... | head -1``), further output is dropped quietly and the command still
finishes its work (the plot, the saved agent, the recording). A run ended by Ctrl-C or
SIGTERM stops at a step boundary and keeps what it did: the summary, the plot, the saved
agent and the recording cover the same completed steps, and the exit status is 130
(SIGINT) or 143 (SIGTERM); a second signal is noted, not obeyed, while the run finishes its
outputs, and a third stops at once (:mod:`testbed.cli.run.signals`). An output that fails
during a run (a full disk) ends it the same way, and one line names the file (exit status 1). ``--save`` stores the world's state beside the agent where the
world can snapshot it, and ``--resume`` then continues the run exactly; other worlds
restart from ``reset(seed)``, as the command says. ``becca run`` without ``--seed``
draws a seed, prints it and records it, so that ``--seed N`` repeats the r
Each command is a module of this package (``worlds``, ``run``, ``bench``, ``sweep``, ``bsuite``,
``new_world``, ``check_world``, ``replay``, ``report``, ``export``) with ``add_parser``, which
declares its arguments, and ``command``, which carries it out; :mod:`testbed.cli.main` puts
them together. What they share is in :mod:`testbed.cli.common`.
"""

from .startup import quiet_interrupts_while_starting

quiet_interrupts_while_starting()  # first: the imports below take a while

from .common import (  # noqa: E402
    EXIT_INTERRUPTED,
    EXIT_USAGE,
    UsageError,
    parse_options,
    parse_value,
    plot_suffixes,
    seed_value,
    sigterm_as_ctrl_c,
)
from .main import build_parser, main  # noqa: E402
from .worlds import source_of  # noqa: E402

__all__ = [
    "EXIT_INTERRUPTED",
    "EXIT_USAGE",
    "UsageError",
    "build_parser",
    "main",
    "parse_options",
    "parse_value",
    "plot_suffixes",
    "seed_value",
    "sigterm_as_ctrl_c",
    "source_of",
]
