"""Where a measured number comes from: a description of the machine and the code, for result files (ROS-free)."""

from __future__ import annotations

import os
import platform
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from shepherd_core.provenance import provenance


def _cpu_model() -> str:
    """The CPU model name from /proc/cpuinfo, else platform.processor() (may be empty)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _version(package: str) -> str | None:
    # Read from the installed metadata so that describing the machine does not import torch.
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return None


def machine_info() -> dict[str, Any]:
    """Host, CPU, cores, load averages (1, 5, 15 min) at call time, nice, library versions, and
    ``provenance`` (git commit, dirty tree, source hash: :func:`shepherd_core.provenance.provenance`).

    Call it before measuring: ``load_avg_at_start`` is the load when the call is made.
    ``torch`` is None where torch is not installed.
    """
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return {
        "host": platform.node(),
        "cpu": _cpu_model(),
        "cpu_count": os.cpu_count(),
        "usable_cores": usable,
        "load_avg_at_start": [round(x, 2) for x in os.getloadavg()],
        "nice": os.nice(0),
        "omp_num_threads": os.environ.get("OMP_NUM_THREADS"),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "torch": _version("torch"),
        "numba": _version("numba"),
        "llvmlite": _version("llvmlite"),
        "platform": platform.platform(),
        "provenance": provenance(),
    }
