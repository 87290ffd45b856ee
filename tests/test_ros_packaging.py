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
