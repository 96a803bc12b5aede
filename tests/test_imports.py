"""The application modules import each other without a circle (lazy imports inside functions
included; imports under ``if TYPE_CHECKING:`` are for annotations only and left out)."""
import re
from pathlib import Path

APPS = Path(__file__).resolve().parents[1] / "apps"


def import_graph() -> dict:
    modules = {p.stem for p in APPS.glob("*.py")}
    graph = {}
    for name in modules:
        source = re.sub(r"if TYPE_CHECKING:\n(?:    .*\n)+", "", (APPS / f"{name}.py").read_text())
        found = set(re.findall(r"from \.(\w+) import", source)) | set(re.findall(r"from tisph\.apps\.(\w+) import", source))
        for group in re.findall(r"from \. import ([\w, ]+)", source):
            found |= {part.strip() for part in group.split(",")}
        graph[name] = {m for m in found if m in modules and m != name}
    return graph


def test_no_application_module_imports_itself_through_others():
    graph = import_graph()
    assert "_cli" in graph and "_swift" in graph["_cli"]  # the graph sees lazy imports
    circles = []
    for start in graph:
        stack = [(start, [start])]
        while stack:
            node, path = stack.pop()
            for nxt in graph[node]:
                if nxt == start:
                    circles.append(" -> ".join(path + [start]))
                elif nxt not in path:
                    stack.append((nxt, path + [nxt]))
    assert circles == []
