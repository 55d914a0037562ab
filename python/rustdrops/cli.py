"""The ``rustdrops`` command. Subcommands live in ``cli_*`` modules, each exposing
``register(subparsers)``; user errors print one ``error: ...`` line and exit with code 2."""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from .errors import ConfigError, RustdropsError

# modules that add subcommands (a missing optional one is skipped)
SUBCOMMAND_MODULES = (
    "rustdrops.cli_run",
    "rustdrops.cli_analysis",
    "rustdrops.cli_sweep",
    "rustdrops.cli_bench",
)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2 (argparse's own code)
        sys.stderr.write(f"error: {message}\n")
        raise SystemExit(2)


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    p = _Parser(
        prog="rustdrops",
        description="Multiphase-field simulations of dense suspensions of deformable droplets "
        "in a Poiseuille channel (the model of the seed paper: Cahn-Hilliard or Allen-Cahn "
        "droplet fields on co-moving subdomains, repelling by overlap).",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--version", action="version", version=f"rustdrops {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in SUBCOMMAND_MODULES:
        try:
            mod = importlib.import_module(name)
        except ModuleNotFoundError as e:
            if e.name == name:
                continue
            raise
        mod.register(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except ConfigError as e:
        sys.stderr.write(f"error: {e}\n")
        return 2
    except RustdropsError as e:
        sys.stderr.write(f"error: {e}\n")
        return 1
    except KeyboardInterrupt:
        sys.stderr.write("error: interrupted (what was flushed is kept; use --resume)\n")
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
