"""``hair list``: the scenarios."""

from __future__ import annotations

import argparse


def cmd_list(args: argparse.Namespace) -> int:
    from hair.scenario import load_scenario, scenario_names

    names = scenario_names()
    width = max((len(n) for n in names), default=0)
    for name in names:
        print(f"{name:<{width}}  {load_scenario(name).summary_line}")
    return 0


def add_parser(sub) -> None:
    """The ``listing`` command's flags."""
    lst = sub.add_parser("list", help="list the scenarios")
    lst.set_defaults(func=cmd_list)
