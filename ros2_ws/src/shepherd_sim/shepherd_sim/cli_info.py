"""`ros2 run shepherd_sim info`: report where and how shepherd_sim is installed.

Prints the package version, its install prefix and share directory, the parameter file that
would be used (``--params PATH`` if given, else the core's packaged
``shepherd_core/config/shepherd.yaml``) and whether it exists, and the ROS arguments it was given. ``--json``
prints the same as one JSON object; ``--exit-code N`` exits with status N afterwards (useful to check that
wrappers such as ``ros2 run`` pass exit codes through).
"""

import argparse
import json
import sys
from importlib import metadata
from pathlib import Path

from ament_index_python.packages import PackageNotFoundError, get_package_prefix, get_package_share_directory

from shepherd_core.params import DEFAULT_PARAMS_FILE

PACKAGE = "shepherd_sim"


def split_ros_args(argv):
    """Split argv (without argv[0]) into (user args, ROS args), like rclpy does.

    ROS args are the tokens inside each ``--ros-args ... [--]`` block, the markers excluded.
    """
    user, ros = [], []
    in_ros = False
    for tok in argv:
        if tok == "--ros-args":
            in_ros = True
        elif in_ros and tok == "--":
            in_ros = False
        elif in_ros:
            ros.append(tok)
        else:
            user.append(tok)
    return user, ros


def _version():
    try:
        return metadata.version(PACKAGE)
    except metadata.PackageNotFoundError:
        return "unknown (not installed as a distribution)"


def _ament_locations():
    try:
        return get_package_prefix(PACKAGE), get_package_share_directory(PACKAGE)
    except (PackageNotFoundError, LookupError, ValueError):
        return None, None


def collect(params=None, ros_args=()):
    """Return the report as a dict."""
    chosen = Path(params).expanduser().resolve() if params else DEFAULT_PARAMS_FILE
    prefix, share = _ament_locations()
    return {
        "package": PACKAGE,
        "version": _version(),
        "module_dir": str(Path(__file__).resolve().parent),
        "prefix": prefix,
        "share_dir": share,
        "params_file": str(chosen),
        "params_file_source": "--params" if params else "packaged default",
        "params_file_exists": chosen.is_file(),
        "ros_args": list(ros_args),
        "python": sys.executable,
    }


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    user, ros = split_ros_args(argv)
    parser = argparse.ArgumentParser(
        prog="info",
        description=__doc__.splitlines()[0],
        epilog="Any --ros-args ... [--] block is accepted and reported.",
    )
    parser.add_argument("--params", metavar="PATH", help="parameter file to resolve instead of the packaged default")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--exit-code", type=int, default=0, metavar="N", help="exit with status N after printing (default 0)"
    )
    args = parser.parse_args(user)
    report = collect(args.params, ros)
    if args.json:
        print(json.dumps(report, sort_keys=True))
    else:
        width = max(len(k) for k in report)
        for key, value in report.items():
            print(f"{key:<{width}}  {value}")
    return args.exit_code


if __name__ == "__main__":
    sys.exit(main())
