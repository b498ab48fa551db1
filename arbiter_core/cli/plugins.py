"""``arbiter plugins``: every registered component, by kind, with the plugin providing it."""
from __future__ import annotations

import argparse
import json

from arbiter_core.registry import get_registry

NAME = "plugins"
HELP = "list every registered component by kind, with the plugin providing it"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")


def run(args: argparse.Namespace) -> int:
    """List the registry: a table per kind (or JSON), then any plugin that failed to load."""
    reg = get_registry()
    rows = reg.as_table()
    failures = reg.failures
    if args.json:
        out = [dict(zip(("kind", "name", "plugin", "description"), r)) for r in rows]
        out += [{"kind": "failed-plugin", "name": f.plugin, "plugin": f.plugin, "description": f.dist,
                 "error": f.error} for f in failures]
        print(json.dumps(out, indent=2))
        return 0
    wn = max([len(r[1]) for r in rows] + [4])
    wp = max([len(r[2]) for r in rows] + [6])
    kind = None
    for k, name, plugin, desc in rows:
        if k != kind:
            print(f"{k}:")
            kind = k
        print(f"  {name:<{wn}}  {plugin:<{wp}}  {desc}".rstrip())
    if not rows:
        print("no components registered")
    if failures:
        print("failed plugins (skipped; ARBITER_DISABLE_PLUGIN_AUTOLOAD=1 loads no third-party plugin):")
        for f in failures:
            print(f"  {f.plugin}  {f.dist}  {f.error}")
    return 0
