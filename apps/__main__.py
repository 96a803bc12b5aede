"""The ``tisph`` console script: ``tisph <scene or tool> [options]`` (also ``python -m tisph.apps``).

``tisph kh --compare`` is ``python -m tisph.apps.kh --compare``; ``tisph --help`` lists the
scenes (from their own declarations) and the tools.
"""
from __future__ import annotations

import importlib
import sys

from tisph._version import __version__
from tisph.scenes import SCENES, scene_declaration

#: The tools, in the order ``tisph --help`` lists them: each a module tisph.tools.<name> with ``main(argv)``.
TOOLS = ("render", "report", "stability", "formulation_table", "results_page", "reference")


def _summary(name: str) -> str:
    if name in SCENES:
        return scene_declaration(name).description.split(".  ")[0].rstrip(".")  # its first sentence
    module = importlib.import_module(f"tisph.tools.{name}")
    first = " ".join((module.__doc__ or "").strip().split("\n\n")[0].split())
    return first.split(": ``")[0].rstrip(".:")


def usage() -> str:
    width = max(len(n) for n in (*SCENES, *TOOLS))
    lines = ["usage: tisph <scene or tool> [options]     (tisph <name> --help for its options)", "",
             "scenes:"]
    lines += [f"  {name:<{width}}  {_summary(name)}" for name in SCENES]
    lines += ["", "tools:"]
    lines += [f"  {name.replace('_', '-'):<{width}}  {_summary(name)}" for name in TOOLS]
    lines += ["", "options: -h, --help (this list), --version"]
    return "\n".join(lines)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv:
        print(usage(), file=sys.stderr)
        return 2
    if argv[0] in ("-h", "--help"):
        print(usage())
        return 0
    if argv[0] == "--version":
        print(f"tisph {__version__}")
        return 0
    name = argv[0].replace("-", "_")
    if name not in (*SCENES, *TOOLS):
        print(f"error: unknown scene or tool {argv[0]!r} (choose from "
              f"{', '.join((*SCENES, *(t.replace('_', '-') for t in TOOLS)))})", file=sys.stderr)
        return 2
    if name in SCENES:
        from ._cli import main as scene_main

        return scene_main(scene_declaration(name), argv[1:], prog=f"tisph {name}")
    return importlib.import_module(f"tisph.tools.{name}").main(argv[1:])


if __name__ == "__main__":
    sys.exit(main())
