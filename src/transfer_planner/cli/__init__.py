"""Command-line interface ``transfer-planner``.

Each sub-command lives in its own module exposing ``register(subparsers)``, which adds a parser
whose ``func`` attribute runs the command and returns an exit code. This module is the only place
that configures logging. Bad input (``InputError``) prints one line and exits with code 2.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys

from transfer_planner.errors import InputError

# Sub-command modules, in the order they appear in --help.
COMMAND_MODULES: tuple[str, ...] = ("forces", "train", "dataset", "robot")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="transfer-planner",
        description="Plan cradle-hold patient transfers for a dual-arm nursing-care robot.",
    )
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output (-vv for debug)")
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(f"transfer_planner.cli.{name}").register(subparsers)
    return parser



def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=(logging.WARNING, logging.INFO, logging.DEBUG)[min(args.verbose, 2)],
        format="%(levelname)s %(name)s: %(message)s",
    )
    try:
        return int(args.func(args) or 0)
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


