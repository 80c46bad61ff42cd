"""``prfplan`` command line: argument parsing and error reporting.

Every failure caused by the user's input ends in ONE readable line on stderr and a
non-zero exit status (2 for misuse, 1 for a plan that failed); never a traceback.
"""

from __future__ import annotations

import argparse
import sys

from prfplan.errors import PrfError

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2


class _Parser(argparse.ArgumentParser):
    """argparse that reports errors in one line with our prefix and exit code 2."""

    def error(self, message: str):  # pragma: no cover - exercised through the CLI tests
        self.exit(EXIT_USAGE, f"prfplan: error: {message} (see '{self.prog} --help')\n")


def fault_node(text: str) -> tuple[int, int]:
    """Parse ``I,J`` into a node ``(i, j)``."""
    parts = text.split(",")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"--fault: expected I,J (two integers), found {text!r}")
    try:
        return int(parts[0]), int(parts[1])
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--fault: expected I,J (two integers), found {text!r}"
        ) from None


def point(text: str) -> tuple[float, float]:
    """Parse ``X,Y`` (metres) into a point."""
    parts = text.split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        return float(parts[0]), float(parts[1])
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y (two numbers, m), found {text!r}") \
            from None


def non_negative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, found {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, found {value}")
    return value


def build_parser() -> argparse.ArgumentParser:
    from prfplan.cli import commands

    parser = _Parser(
        prog="prfplan",
        description="Plan and simulate a two-wheeled robot with the Probability Recursive "
        "Function (PRF) method of Khalil & Kazem (2009).",
    )
    parser.add_argument("--version", action="version", version=f"prfplan {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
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
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.handler(args) or EXIT_OK)
    except PrfError as exc:
        print(f"prfplan: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:  # pragma: no cover - e.g. `prfplan paths 10 10 | head`
        sys.stderr.close()
        return EXIT_OK
    except OSError as exc:
        name = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
        print(f"prfplan: error: {name}{exc.strerror or exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("prfplan: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
