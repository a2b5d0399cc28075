"""Entry point of the ``xmodal`` command and ``python -m app``.

With no arguments it opens the desktop window on the demo data; with a
subcommand it works headless.  Each subcommand lives in its own module under
:mod:`app.commands` and provides ``HELP``, ``add_arguments(parser)`` and
``run(args) -> int``.
"""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import sys
import warnings

import app.commands
from app import __version__


def command_names() -> list[str]:
    """Every module in :mod:`app.commands` is a subcommand (``export_sensors`` → ``export-sensors``)."""
    return sorted(m.name for m in pkgutil.iter_modules(app.commands.__path__) if not m.name.startswith("_"))


def _load(name: str):
    return importlib.import_module(f"app.commands.{name}")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="xmodal",
        description="Compare human motion across optical mocap and inertial sensors. "
                    "Without a subcommand the desktop window opens on the demo data.")
    parser.add_argument("--version", action="version", version=f"xmodal {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in command_names():
        module = _load(name)
        cmd = sub.add_parser(name.replace("_", "-"), help=module.HELP, description=module.HELP)
        module.add_arguments(cmd)
        cmd.set_defaults(_run=module.run)
    return parser


def _open_window(argv: list[str]) -> int:
    try:
        gui = importlib.import_module("app.ui.launch")
    except ModuleNotFoundError as exc:
        if exc.name != "app.ui.launch":
            raise
        from app.io.demo_files import ensure_demo_data
        paths = ensure_demo_data()
        print("xmodal: the desktop window is not part of this build yet.\n"
              f"The demo data is ready in {paths.folder}; try:\n"
              f"  xmodal info {paths.c3d}\n"
              f"  xmodal features {paths.c3d} --set ghat --out demo_ghat.csv")
        return 0
    return gui.launch(argv)


_NUMERICAL = ("encountered in", "empty slice", "All-NaN", "Degrees of freedom", "overflow", "divide by zero")


def _numerical(item) -> bool:
    """numpy's floating-point warnings (NaN gaps met by a mean, inf by a product): the readers refuse the
    values that would make a result wrong, so on a successful run these only say gaps were met."""
    return issubclass(item.category, RuntimeWarning) and any(n in str(item.message) for n in _NUMERICAL)


def _report_warnings(caught) -> None:
    """Warnings of a command that succeeded, one short line each (at most three), instead of
    Python's two-line dump with a source line."""
    seen = []
    for item in caught:
        if _numerical(item):
            continue
        text = " ".join(str(item.message).split())[:200]
        if text not in seen:
            seen.append(text)
    for text in seen[:3]:
        print(f"xmodal: note: {text}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    """Run xmodal; returns the process exit code."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0].startswith("--smoke-test") or argv[0] == "--replay":
        return _open_window(argv)
    if argv[0] not in {n.replace("_", "-") for n in command_names()} and not argv[0].startswith("-") \
            and os.path.exists(argv[0]):
        return _open_window(argv)  # `xmodal take.c3d`: open files in the window
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        return _open_window([])
    from app.commands._arguments import check_arguments
    from app.io.errors import MotionFileError
    try:
        check_arguments(args)  # ranges of every number given, before the command sizes anything by them
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("default")
            code = int(args._run(args) or 0)
        _report_warnings(caught)
        return code
    except MotionFileError as exc:
        # The error says what is wrong with the file; numerical warnings met on the way
        # (nan in a damaged file, say) would only bury it, so they are dropped.
        print(f"xmodal: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("xmodal: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into `head` and the like: stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except Exception as exc:  # a bug: say so plainly, keep the traceback for those who ask
        from app.io.write_faults import fault_message
        fault = fault_message(exc, getattr(args, "out", None))
        if fault:  # a full disk, a read-only folder: the user's to fix, not a bug
            print(f"xmodal: error: {fault}", file=sys.stderr)
            return 2
        if os.environ.get("XMODAL_DEBUG"):
            raise
        print(f"xmodal: internal error ({type(exc).__name__}: {exc}). This is a bug in xmodal; "
              "run again with XMODAL_DEBUG=1 for the details and report them.", file=sys.stderr)
        return 3
