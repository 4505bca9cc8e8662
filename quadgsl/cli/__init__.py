"""The ``quadgsl`` command: one registry of command modules and one error boundary.

Every module in :data:`COMMAND_MODULES` exposes ``register(subparsers)`` adding its subcommands;
a subcommand sets ``func(args) -> int``. Registration is cheap (no numpy, mujoco or torch):
handlers import the heavy modules when they run.

Grammar shared by every command (see :mod:`quadgsl.cli.args`): ``--json`` and ``--no-progress``
before or after the subcommand; ``--policy`` and ``--scenarios`` take space-separated values;
``--seeds`` is a list (``0-4``, ``0,3,7``); ``--out`` is a folder where a command writes several
files and a file where it writes one; ``--workers`` defaults to the cores available; a value with a
leading minus (``--command -0.15,0,0``) is a value.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import re
import sys
from collections.abc import Sequence
from typing import NoReturn

from quadgsl import QuadgslError, __version__
from quadgsl.budget import parse_size, set_memory_limit
from quadgsl.cli.args import (
    add_global_options,
    flush_deprecations,
    join_negative_values,
    value_options,
)

#: Modules that contribute subcommands, in the order they appear in ``--help``.
COMMAND_MODULES: tuple[str, ...] = (
    "quadgsl.cli.body",  # walk, posture
    "quadgsl.cli.mission",  # run, demo
    "quadgsl.cli.replay",  # replay, view
    "quadgsl.cli.fields",  # fields, import
    "quadgsl.cli.search",  # train, eval, export
    "quadgsl.cli.experiments",  # sweep, campaign
    "quadgsl.cli.tune",  # tune, tune show
    "quadgsl.cli.bench",  # bench search
)


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line, ``PROG: error: MESSAGE`` (exit 2)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _finish(parser: argparse.ArgumentParser) -> None:
    """Give every subcommand parser the global options and its full name (``cli_prog``)."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                if "--json" not in sub._option_string_actions:
                    add_global_options(sub)
                sub.set_defaults(cli_prog=sub.prog)
                _finish(sub)


def build_parser() -> argparse.ArgumentParser:
    """The ``quadgsl`` parser with every registered subcommand."""
    parser = Parser(
        prog="quadgsl",
        description="MuJoCo quadruped with olfaction: walking, plumes, gas-source search.",
    )
    parser.add_argument("--version", action="version", version=f"quadgsl {__version__}")
    add_global_options(parser, top=True)
    # dest is not "command": `quadgsl walk --command VX,VY,WZ` uses that name for its own option
    sub = parser.add_subparsers(dest="subcommand", metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    parser.set_defaults(cli_prog=parser.prog)
    _finish(parser)
    return parser


def parse_args(
    argv: Sequence[str] | None = None, parser: argparse.ArgumentParser | None = None
) -> argparse.Namespace:
    """Parse a ``quadgsl`` command line (``sys.argv[1:]`` by default) as :func:`main` does,
    values with a leading minus included (``--command -0.15,0,0``)."""
    parser = parser or build_parser()
    raw = list(sys.argv[1:] if argv is None else argv)
    return parser.parse_args(join_negative_values(raw, value_options(parser)))


def _silence_stdout() -> None:
    """Point stdout at /dev/null so that the interpreter's final flush does not fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # stdout without a file descriptor (captured)
        pass


class _MujocoWarnings(logging.Filter):
    """Drops MuJoCo's warnings, which dm_control's callback logs through absl: the walker counts
    them and names them in its one-line error (``mjWARN_BADQACC``), so the CLI prints them once.
    A record is MuJoCo's when it starts as one of ``mujoco.mju_warningText``'s texts (up to the
    first number); mujoco is imported by then (only its callback logs these)."""

    prefixes: tuple[str, ...] | None = None

    def filter(self, record: logging.LogRecord) -> bool:
        if self.prefixes is None:
            mujoco = sys.modules.get("mujoco")
            if mujoco is None:
                return True
            texts = [mujoco.mju_warningText(i, 0) for i in range(int(mujoco.mjtWarning.mjNWARNING))]
            self.prefixes = tuple(re.split(r"\d", t, maxsplit=1)[0] for t in texts)
        return not record.getMessage().startswith(self.prefixes)


_MUJOCO_WARNINGS = _MujocoWarnings()


def main(argv: Sequence[str] | None = None) -> int:
    """Run one ``quadgsl`` command; returns the exit status. A user error (QuadgslError, OSError,
    MemoryError) is one line ``quadgsl SUBCOMMAND: error: MESSAGE`` and status 2; a closed stdout
    (``| head``) ends silently; Ctrl-C is ``interrupted`` and 130. Deprecated spellings are
    reported on stderr when the command ends."""
    parser = build_parser()
    flush_deprecations(show=False)
    logging.getLogger("absl").addFilter(_MUJOCO_WARNINGS)  # once: a Filter set holds it once
    try:
        args = parse_args(argv, parser)
    except SystemExit as exc:  # --help, --version or a usage error (already printed)
        flush_deprecations(show=False)
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    prog = getattr(args, "cli_prog", "quadgsl")
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        if getattr(args, "max_memory", None) is not None:
            set_memory_limit(parse_size(args.max_memory))
        rc = int(args.func(args) or 0)
        sys.stdout.flush()
    except BrokenPipeError:
        _silence_stdout()
        flush_deprecations(show=False)
        return 0
    except KeyboardInterrupt:
        flush_deprecations()
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    except (QuadgslError, OSError, MemoryError) as exc:
        flush_deprecations(show=False)
        print(f"{prog}: error: {_describe(exc)}", file=sys.stderr)
        return 2
    flush_deprecations()
    return rc


def _describe(exc: BaseException) -> str:
    """One line for an error: its message, or for an OSError the file and the reason."""
    if isinstance(exc, MemoryError):
        return f"out of memory{': ' + str(exc) if str(exc) else ''}"
    if isinstance(exc, OSError) and not isinstance(exc, QuadgslError) and exc.strerror:
        where = f"{exc.filename}: " if exc.filename else ""
        return f"{where}{exc.strerror}"
    return " ".join(str(exc).split()) or type(exc).__name__


if __name__ == "__main__":
    sys.exit(main())
