"""Rewrite manylinux build paths in the ROS 2 wheels' exported CMake files (idempotent).

The ros-jazzy-* wheels were built in a manylinux image, so their exported CMake targets
(share/*/cmake/*.cmake) name /opt/python/cp311-cp311/include/python3.11 and that image's numpy
include directory. CMake's generate step fails on those paths when a workspace package
(shepherd_msgs) builds against the venv. This script points them at this interpreter's include
dir and numpy.get_include(). Run it with the venv's python, after every pip install.
"""

import pathlib
import sys
import sysconfig

import numpy

OLD_PY_INCLUDE = "/opt/python/cp311-cp311/include/python3.11"
OLD_NUMPY_INCLUDE = "/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include"


def main() -> int:
    prefix = pathlib.Path(sys.prefix)
    new_py_include = sysconfig.get_paths()["include"]
    new_numpy_include = numpy.get_include()
    changed = 0
    for path in sorted((prefix / "share").glob("*/cmake/*.cmake")):
        try:
            text = path.read_text()
        except (UnicodeDecodeError, OSError):
            continue
        if OLD_PY_INCLUDE not in text and OLD_NUMPY_INCLUDE not in text:
            continue
        # numpy path first: it does not contain the python include path, but keep order explicit.
        new = text.replace(OLD_NUMPY_INCLUDE, new_numpy_include)
        new = new.replace(OLD_PY_INCLUDE, new_py_include)
        if new != text:
            path.write_text(new)
            changed += 1
    print(f"fix_cmake_exports: {changed} file(s) rewritten under {prefix}/share")
    return 0


if __name__ == "__main__":
    sys.exit(main())
