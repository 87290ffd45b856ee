"""The ROS packages' package.xml files declare what their modules import, and dependencies run forward.

Reads the sources as text (ast), so it needs no ROS environment: shepherd_sim may use only the core;
shepherd_herder and shepherd_bag may use shepherd_sim and the core; shepherd_bringup may use them all.
"""

from __future__ import annotations

import ast
import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parent.parent / "ros2_ws" / "src"
# Allowed shepherd packages per package: forward only (nothing imports a package that depends on it).
ALLOWED = {
    "shepherd_sim": {"shepherd_core", "shepherd_msgs"},
    "shepherd_herder": {"shepherd_core", "shepherd_msgs", "shepherd_sim"},
    "shepherd_bag": {"shepherd_core", "shepherd_msgs", "shepherd_sim"},
    "shepherd_bringup": {"shepherd_core", "shepherd_msgs", "shepherd_sim", "shepherd_herder", "shepherd_bag"},
}
# Python module -> rosdep key of the packages that are not ROS packages of the same name.
ROSDEP_KEYS = {
    "numpy": "python3-numpy",
    "yaml": "python3-yaml",
    "torch": "python3-torch",
    "matplotlib": "python3-matplotlib",
    "numba": "python3-numba",
    "llvmlite": "python3-llvmlite",
    "mcap": "python3-mcap-pip",
    "mcap_ros2": "python3-mcap-ros2-support-pip",
    "domain_coordinator": "python3-domain-coordinator",
}
MESSAGE_TYPE = re.compile(r"[\"']([a-z_]+_msgs)/msg/")


def declared(package: str) -> set[str]:
    root = ET.parse(SRC / package / "package.xml").getroot()
    return {e.text.strip() for e in root if e.tag in ("depend", "exec_depend")}


def imported(package: str) -> set[str]:
    """Top-level modules imported anywhere in the package's Python sources (own package and stdlib excluded)."""
    found: set[str] = set()
    for path in (SRC / package / package).rglob("*.py"):
        text = path.read_text()
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.Import):
                found.update(a.name.split(".")[0] for a in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                found.add(node.module.split(".")[0])
        found.update(MESSAGE_TYPE.findall(text))  # message classes imported by type name
    return {m for m in found if m != package and m not in sys.stdlib_module_names}


@pytest.mark.parametrize("package", sorted(ALLOWED))
def test_every_import_is_declared(package):
    keys = {ROSDEP_KEYS.get(m, m) for m in imported(package)}
    assert keys - declared(package) == set(), f"{package}/package.xml lacks these imports"


@pytest.mark.parametrize("package", sorted(ALLOWED))
def test_dependencies_run_forward(package):
    ours = {m for m in imported(package) if m.startswith("shepherd_")}
    assert ours <= ALLOWED[package], f"{package} imports {sorted(ours - ALLOWED[package])}"
    declared_ours = {d for d in declared(package) if d.startswith("shepherd_")}
    assert declared_ours <= ALLOWED[package], (
        f"{package}/package.xml depends on {sorted(declared_ours - ALLOWED[package])}"
    )


MAX_MODULE_LINES = 600


def modules() -> dict[str, Path]:
    """Every Python module of the ros2_ws packages by dotted name (a package by its own name)."""
    found = {}
    for package_dir in sorted(p for p in SRC.iterdir() if (p / p.name).is_dir()):
        for path in (package_dir / package_dir.name).rglob("*.py"):
            parts = path.relative_to(package_dir).with_suffix("").parts
            found[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return found


def imported_modules(name: str, path: Path, known: dict[str, Path]) -> set[str]:
    """The modules of ``known`` that ``name`` imports anywhere (function-level and TYPE_CHECKING imports too):
    ``from a import b`` counts as importing the module ``a.b`` where there is one, else ``a``."""
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    targets = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package[: len(package) - node.level + 1] + [base]).strip(".")
            targets += [base] + [f"{base}.{a.name}" for a in node.names]
    found = set()
    for target in targets:
        while target and target not in known:
            target = target.rpartition(".")[0]
        if target and target != name:
            found.add(target)
    return found


def import_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return cycles


def test_import_cycles_are_found():
    assert import_cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert import_cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycle():
    """No modules of ros2_ws import each other, directly or through others (function-level imports included)."""
    known = modules()
    graph = {name: imported_modules(name, path, known) for name, path in known.items()}
    assert graph["shepherd_core.studies.sweeps"] >= {"shepherd_core.evaluation.evaluate"}  # the graph sees imports
    assert import_cycles(graph) == []


def test_no_module_over_the_line_limit():
    too_long = {
        name: n for name, path in modules().items() if (n := len(path.read_text().splitlines())) > MAX_MODULE_LINES
    }
    assert too_long == {}, f"modules over {MAX_MODULE_LINES} lines: split them by responsibility"
