"""Regenerate the parameter tables of README.md from the registry: ``python -m service.tools.readme``.

The tables sit between ``<!-- params:start -->`` and ``<!-- params:end -->``; the rest
of the README is left as it is.
"""

from __future__ import annotations

import sys
from pathlib import Path

from segmentation import DEFAULT_METHOD, METHODS, Param

from ..params import LOAD_PARAMS, OUTPUT_PARAMS, describe_range, method_params

__all__ = ["parameter_tables", "main"]

START, END = "<!-- params:start -->", "<!-- params:end -->"


def _cell(text: object) -> str:
    return str(text).replace("|", "\\|")


def _default(p: Param) -> str:
    return "unset" if p.default is None else f"`{p.default}`"


def parameter_tables() -> str:
    """Markdown: the methods, then method, output and bare-image parameters."""
    lines = ["| method | what it does |", "|---|---|"]
    for m in METHODS.values():
        default = " (default)" if m.name == DEFAULT_METHOD else ""
        aliases = "".join(f"; also accepted as `{a}`" for a in m.aliases)
        lines.append(f"| `{m.name}`{default} | {_cell(m.description)}{aliases} |")
    lines += ["", "Method parameters (where methods differ, one row per variant):", "",
              "| parameter | methods | default | accepts | meaning |", "|---|---|---|---|---|"]
    for name, variants in method_params().items():
        for p, names in variants:
            which = "all" if len(names) == len(METHODS) else ", ".join(names)
            lines.append(f"| `{name}` | {which} | {_default(p)} | {_cell(describe_range(p))} | "
                         f"{_cell(p.description)} |")
    bare = "Bare-image parameters (a map YAML or an OccupancyGrid carries its own):"
    for title, group in (("Output parameters:", OUTPUT_PARAMS), (bare, LOAD_PARAMS)):
        lines += ["", title, "", "| parameter | default | accepts | meaning |", "|---|---|---|---|"]
        lines += [f"| `{p.name}` | {_default(p)} | {_cell(describe_range(p))} | {_cell(p.description)} |"
                  for p in group]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    path = Path(argv[0]) if argv else Path(__file__).resolve().parents[2] / "README.md"
    text = path.read_text()
    if START not in text or END not in text:
        print(f"{path}: no {START} ... {END} block", file=sys.stderr)
        return 1
    head, rest = text.split(START, 1)
    _, tail = rest.split(END, 1)
    path.write_text(f"{head}{START}\n{parameter_tables()}\n{END}{tail}")
    print(f"updated the parameter tables of {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
