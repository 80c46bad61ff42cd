"""``prfplan`` command line: argument parsing and error reporting.

Every failure caused by the user's input ends in ONE readable line on stderr and a
non-zero exit status (2 for misuse, 1 for a plan that failed); never a traceback.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading

from prfplan.cli import commands
from prfplan.cli.args import EXIT_OK, EXIT_USAGE, OneLineParser, outputs_whole_or_none
from prfplan.errors import PrfError

#: exit status after SIGTERM (128 + 15, as a shell reports a terminated process)
EXIT_TERMINATED = 128 + signal.SIGTERM


class Terminated(BaseException):
    """Raised by the CLI's SIGTERM handler, so that cleanup (temporary files, outputs of
    the interrupted command) runs as it does for Ctrl-C."""


def one_line(text: str) -> str:
    """``text`` with every non-printable character (a newline, a control character from a
    file) escaped, so that an error is always ONE line."""
    if text.isprintable():
        return text
    return "".join(ch if ch.isprintable() else repr(ch)[1:-1] for ch in text)


def _on_sigterm(signum, frame) -> None:
    raise Terminated(signum)


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(
        prog="prfplan",
        description="Plan and simulate a two-wheeled robot with the Probability Recursive "
        "Function (PRF) method of Khalil & Kazem (2009).",
    )
    parser.add_argument("--version", action="version", version=f"prfplan {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineParser)
    sub.required = True
    for spec in commands.COMMANDS:
        p = sub.add_parser(spec.name, help=spec.help, description=spec.help)
        spec.add_arguments(p)
        p.set_defaults(handler=spec.run)
    return parser


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("prfplan")
    except PackageNotFoundError:  # pragma: no cover
        return "unknown"


def main(argv: list[str] | None = None) -> int:
    """Run the command line ``argv`` (default ``sys.argv[1:]``); returns the exit status.
    While it runs, SIGTERM raises :class:`Terminated` (restored afterwards)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    in_main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _on_sigterm) if in_main else None
    try:
        return _run(args)
    finally:
        if in_main:
            signal.signal(signal.SIGTERM, signal.SIG_DFL if previous is None else previous)


def _run(args: argparse.Namespace) -> int:
    try:
        with outputs_whole_or_none():
            return int(args.handler(args) or EXIT_OK)
    except PrfError as exc:
        print(f"prfplan: error: {one_line(str(exc))}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:  # pragma: no cover - e.g. `prfplan paths 10 10 | head`
        sys.stderr.close()
        return EXIT_OK
    except OSError as exc:
        name = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
        print(f"prfplan: error: {one_line(name + str(exc.strerror or exc))}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("prfplan: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        print("prfplan: terminated", file=sys.stderr)
        return EXIT_TERMINATED
    except RecursionError:  # pragma: no cover - the YAML depth limit stops it first
        print("prfplan: error: input nested too deeply", file=sys.stderr)
        return EXIT_USAGE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
