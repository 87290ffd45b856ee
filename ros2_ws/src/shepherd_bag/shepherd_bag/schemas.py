"""What a rosbag2 MCAP bag says about its channels: the ``ros2msg`` schema text of a message type
(its .msg file with its dependencies, read from the ament index) and the offered QoS profiles in
rosbag2's v9 YAML form. Durations in ns."""

from __future__ import annotations

import pathlib
import re
from typing import Sequence

import yaml

from shepherd_bag.errors import BagError

INFINITE_SEC, INFINITE_NSEC = 9223372036, 854775807  # RMW_DURATION_INFINITE as rosbag2 writes it
_PRIMITIVES = {
    "bool",
    "byte",
    "char",
    "float32",
    "float64",
    "int8",
    "uint8",
    "int16",
    "uint16",
    "int32",
    "uint32",
    "int64",
    "uint64",
    "string",
    "wstring",
}
_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:<=\d+)?(?:\[[^\]]*\])?\s+")


# --- message definitions --------------------------------------------------------------------


def split_type(type_name: str) -> tuple[str, str]:
    """``'pkg/msg/Type'`` or ``'pkg/Type'`` -> ``('pkg', 'Type')``."""
    parts = type_name.split("/")
    if len(parts) == 3 and parts[1] == "msg":
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise BagError(f"message type {type_name!r} is not of the form pkg/msg/Type")


def full_type_name(type_name: str) -> str:
    """Canonical ROS 2 name ``pkg/msg/Type``."""
    pkg, name = split_type(type_name)
    return f"{pkg}/msg/{name}"


def _msg_file(pkg: str, name: str) -> pathlib.Path:
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    try:
        path = pathlib.Path(get_package_share_directory(pkg)) / "msg" / f"{name}.msg"
    except PackageNotFoundError:
        raise BagError(
            f"package {pkg!r} not found on AMENT_PREFIX_PATH (needed for the {pkg}/msg/{name} schema)"
        ) from None
    if not path.is_file():
        raise BagError(f"no message definition {path}")
    return path


def _dependencies(text: str, pkg: str) -> list[str]:
    """Non-primitive field types of one .msg text, as written (``pkg/Type``), sorted like rosbag2."""
    deps = set()
    for field_type in _FIELD_TYPE.findall(text):
        if field_type in _PRIMITIVES:
            continue
        deps.add(field_type if "/" in field_type else f"{pkg}/{field_type}")
    return sorted(deps)


def message_definition(type_name: str) -> str:
    """The ``ros2msg`` schema text of ``type_name``: its .msg file, then every dependency once.

    Same layout as rosbag2's local message definition source: depth first, dependencies in sorted
    order, each preceded by a line of 80 ``=`` and ``MSG: pkg/Type``. The .msg files are read from
    the packages' share directories (ament index).
    """
    seen: set[str] = set()

    def expand(name: str) -> str:
        pkg, msg = split_type(name)
        text = _msg_file(pkg, msg).read_text()
        out = text
        for dep in _dependencies(text, pkg):
            if dep not in seen:
                seen.add(dep)
                out += "\n" + "=" * 80 + "\nMSG: " + dep + "\n" + expand(dep)
        return out

    return expand(type_name)


# --- QoS ------------------------------------------------------------------------------------


def qos_profile(
    history: str = "keep_last",
    depth: int = 10,
    reliability: str = "reliable",
    durability: str = "volatile",
    liveliness: str = "automatic",
    deadline_ns: int | None = None,
    lifespan_ns: int | None = None,
    lease_ns: int | None = None,
) -> dict:
    """One offered QoS profile in rosbag2's v9 form (policy names as in ``rmw_qos_*_to_str``).

    Durations in ns; ``None`` (or 0, rclpy's "default") means infinite.
    """

    def duration(ns: int | None) -> dict:
        if not ns or ns >= INFINITE_SEC * 10**9 + INFINITE_NSEC:
            return {"sec": INFINITE_SEC, "nsec": INFINITE_NSEC}
        return {"sec": int(ns // 10**9), "nsec": int(ns % 10**9)}

    return {
        "history": history,
        "depth": int(depth),
        "reliability": reliability,
        "durability": durability,
        "deadline": duration(deadline_ns),
        "lifespan": duration(lifespan_ns),
        "liveliness": liveliness,
        "liveliness_lease_duration": duration(lease_ns),
        "avoid_ros_namespace_conventions": False,
    }


def qos_yaml(profiles: Sequence[dict]) -> str:
    """The ``offered_qos_profiles`` channel metadata string (a YAML list, as rosbag2 writes it)."""
    return yaml.safe_dump(list(profiles), default_flow_style=False, sort_keys=False).strip() if profiles else ""
