"""The ``becca`` command line put together: the parser of every command, and ``main``, which
turns a mistake into one line on stderr and exit status 2, and Ctrl-C into status 130."""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from collections.abc import Sequence

from . import bench, bsuite, check_world, export, new_world, replay, report, run, sweep, worlds
from .common import EXIT_INTERRUPTED, EXIT_USAGE, UsageError
from .startup import started
from .stdout import PipeSafeStdout

COMMANDS = (worlds, run, bench, sweep, bsuite, new_world, check_world, replay, report, export)
"""The command modules, in the order ``becca --help`` lists them."""


def _version() -> str:
    """The installed distribution's version (``becca-testbed``), else the agent package's."""
    from importlib import metadata

    try:
        return metadata.version("becca-testbed")
    except metadata.PackageNotFoundError:
        from becca import __version__

        return __version__


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line instead of usage + message
        raise UsageError(f"{message} (see '{self.prog} --help')")


def build_parser() -> argparse.ArgumentParser:
    """The parser of ``becca`` and all its commands (each sets ``func``, the command to call)."""
    parser = _Parser(
        prog="becca",
        description="BECCA and its testbed: run agents in worlds, benchmark, replay and report.",
    )
    parser.add_argument("--version", action="version", version=f"becca {_version()}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    commands.required = True
    for module in COMMANDS:
        module.add_parser(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``); return the exit status."""
    stdout = sys.stdout = PipeSafeStdout(sys.stdout)
    formatwarning, warnings.formatwarning = warnings.formatwarning, one_line_warning
    try:
        return _main(argv)
    finally:
        sys.stdout = stdout.stream
        warnings.formatwarning = formatwarning


def one_line_warning(message, category, filename, lineno, line=None) -> str:
    """A warning as the command line shows it: ``becca: warning: MESSAGE``, one line, without
    the Python source it came from."""
    text = str(message).strip().splitlines()
    return f"becca: warning: {text[0] if text else category.__name__}\n"


def complete(parser: argparse.ArgumentParser) -> None:
    """Shell completion: when the shell asks (argcomplete sets ``_ARGCOMPLETE``), print the
    completions and exit; else return at once. Turned on by one line in the shell's rc file:
    ``eval "$(register-python-argcomplete becca)"``."""
    if "_ARGCOMPLETE" not in os.environ:
        return
    import argcomplete

    argcomplete.autocomplete(parser)


def _main(argv: Sequence[str] | None) -> int:
    args = None
    try:
        started()  # from here a Ctrl-C is a KeyboardInterrupt, answered below
        parser = build_parser()
        complete(parser)
        args = parser.parse_args(argv)
        return args.func(args)
    except UsageError as error:
        print(f"becca: error: {error}", file=sys.stderr)
        return EXIT_USAGE
    except (ValueError, OSError) as error:
        # Bad input the libraries caught (unknown world or option, a file that is not what it should be).
        message = str(error).splitlines()[0] if str(error) else type(error).__name__
        print(f"becca: error: {message}", file=sys.stderr)
        return EXIT_USAGE
    except ImportError as error:
        # An optional dependency that is not installed: the module and the extra that brings it.
        from worlds.extras import missing_dependency

        message = missing_dependency(error, f"becca {args.command}" if args else None)
        if message is None:
            message = str(error).splitlines()[0] if str(error) else type(error).__name__
        print(f"becca: error: {message}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("becca: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
