"""``prfplan`` command line: argument parsing and error reporting.

Every failure caused by the user's input ends in ONE readable line on stderr and a
non-zero exit status (2 for misuse, 1 for a plan that failed); never a traceback.
"""

from __future__ import annotations

import argparse
import sys

from prfplan.cli import commands
from prfplan.cli.args import EXIT_OK, EXIT_USAGE, OneLineParser
from prfplan.errors import PrfError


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
