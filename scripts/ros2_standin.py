"""Minimal stand-in for the `ros2` command (SHEPHERD_ROS2_STANDIN).

The ROS 2 Jazzy wheels on PyPI carry no ros2cli. This script provides only the `run` verb, with the
real tool's semantics: `ros2 run [--prefix PREFIX] <package> <executable> [args...]` resolves
`<prefix>/lib/<package>/<executable>` through the ament index, passes the remaining argv through
untouched (including `--ros-args ...`), forwards SIGINT/SIGTERM/SIGHUP to the child and exits with
the child's exit code. If a real ros2cli is available (importable, or another `ros2` on PATH), it
is used instead, untouched (set SHEPHERD_ROS2_STANDIN_ONLY=1 to use the stand-in regardless,
as the tests do). scripts/setup installs this file as .venv/bin/ros2.
"""

import os
import shlex
import signal
import subprocess
import sys

# Marker so that the PATH search for a real ros2 never picks up a copy of this stand-in.
MARKER = "SHEPHERD_ROS2_STANDIN"

USAGE = """usage: ros2 run [-h] [--prefix PREFIX] package_name executable_name [argv ...]

This `ros2` is a minimal stand-in for ROS 2's ros2cli, installed by shepherd's scripts/setup
because the ROS 2 Jazzy wheels on PyPI do not include ros2cli. It implements only the `run`
verb, with the real tool's semantics:

  ros2 run <package> <executable> [args...]   run <prefix>/lib/<package>/<executable>
      --prefix PREFIX   prefix command, e.g. 'gdb -ex run --args' (split like a shell)
      all arguments after <executable>, including --ros-args ..., go to the executable;
      SIGINT/SIGTERM/SIGHUP are forwarded to it and its exit code is returned.

Every other verb (topic, node, bag, launch, ...) needs a full ROS 2 Jazzy install
(source /opt/ros/jazzy/setup.bash)."""

FORWARDED = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
SI_KERNEL = 0x80  # si_code of a signal raised by the kernel, e.g. Ctrl-C on the terminal


def _is_standin(path):
    try:
        with open(path, "rb") as f:
            return MARKER.encode() in f.read(65536)
    except OSError:
        return False


def _delegate_to_real_ros2(argv):
    """Exec a real ros2cli if there is one; return only if there is none."""
    if os.environ.get("SHEPHERD_ROS2_STANDIN_ONLY"):
        return
    self_path = os.path.realpath(sys.argv[0])
    for d in os.environ.get("PATH", "").split(os.pathsep):
        cand = os.path.join(d or ".", "ros2")
        if not (os.path.isfile(cand) and os.access(cand, os.X_OK)):
            continue
        if os.path.realpath(cand) == self_path or _is_standin(cand):
            continue
        os.execv(cand, [cand] + argv)
    try:
        from ros2cli.cli import main as ros2cli_main  # noqa: F401
    except ImportError:
        return
    sys.argv = ["ros2"] + argv
    sys.exit(ros2cli_main())


def _executables(prefix, package):
    """All executable files under <prefix>/lib/<package>, as (name, path), like ros2run does."""
    base = os.path.join(prefix, "lib", package)
    found = []
    for dirpath, dirnames, filenames in os.walk(base):
        dirnames[:] = [d for d in dirnames if d != "__pycache__"]
        for name in filenames:
            path = os.path.join(dirpath, name)
            if os.access(path, os.X_OK) and os.path.isfile(path):
                found.append((name, path))
    return sorted(found)


def _run_child(cmd):
    """Run cmd, forward signals once each, return a shell-style exit code."""
    # Block the forwarded signals (and SIGCHLD) so they can be waited for with their siginfo.
    watched = set(FORWARDED) | {signal.SIGCHLD}
    old_mask = signal.pthread_sigmask(signal.SIG_BLOCK, watched)
    try:
        proc = subprocess.Popen(cmd, preexec_fn=lambda: signal.pthread_sigmask(signal.SIG_SETMASK, old_mask))
    except OSError as e:
        signal.pthread_sigmask(signal.SIG_SETMASK, old_mask)
        print(f"ros2 run: cannot execute '{cmd[0]}': {e.strerror}", file=sys.stderr)
        return 126
    try:
        while proc.poll() is None:
            info = signal.sigtimedwait(watched, 0.5)
            if info is None or info.si_signo not in FORWARDED:
                continue  # SIGCHLD (the child exited, stopped or continued), or nothing
            # A terminal Ctrl-C (si_code SI_KERNEL) reaches the whole foreground process group,
            # the child included: forwarding it again would deliver it twice.
            if info.si_signo == signal.SIGINT and info.si_code == SI_KERNEL:
                continue
            try:
                proc.send_signal(info.si_signo)
            except ProcessLookupError:
                pass
            except OSError as e:  # never leave the child running unforwarded: say so and go on
                print(f"ros2 run: could not forward signal {info.si_signo}: {e.strerror}", file=sys.stderr)
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old_mask)
    rc = proc.returncode
    if rc < 0:
        name = signal.Signals(-rc).name if -rc in signal.Signals._value2member_map_ else str(-rc)
        print(f"[ros2run]: {name}", file=sys.stderr)
        return 128 - rc
    if rc != 0:
        print(f"[ros2run]: Process exited with failure {rc}", file=sys.stderr)
    return rc


def cmd_run(args):
    prefix_cmd = []
    while args and args[0].startswith("-"):
        a = args.pop(0)
        if a in ("-h", "--help"):
            print(USAGE)
            return 0
        if a == "--prefix" and args:
            prefix_cmd = shlex.split(args.pop(0))
        elif a.startswith("--prefix="):
            prefix_cmd = shlex.split(a.split("=", 1)[1])
        else:
            print(f"ros2 run: error: unrecognized argument {a}", file=sys.stderr)
            return 2
    if len(args) < 2:
        print(USAGE.splitlines()[0], file=sys.stderr)
        print("ros2 run: error: the following arguments are required: package_name, executable_name", file=sys.stderr)
        return 2
    package, executable, rest = args[0], args[1], args[2:]
    try:
        from ament_index_python.packages import get_package_prefix, PackageNotFoundError
    except ImportError:
        print(
            "ros2 run: ament_index_python is not importable; source scripts/env.sh (or run scripts/setup) first",
            file=sys.stderr,
        )
        return 1
    try:
        prefix = get_package_prefix(package)
    except (PackageNotFoundError, LookupError, ValueError):
        print(f"Package '{package}' not found", file=sys.stderr)
        return 1
    exes = _executables(prefix, package)
    matches = [p for n, p in exes if n == executable]
    if not matches:
        print("No executable found", file=sys.stderr)
        names = sorted({n for n, _ in exes})
        if names:
            print(f"Executables in package '{package}': {' '.join(names)}", file=sys.stderr)
        else:
            print(f"Package '{package}' has no executables under {prefix}/lib/{package}", file=sys.stderr)
        return 1
    if len(matches) > 1:
        print("Multiple executables found:", file=sys.stderr)
        for p in matches:
            print(f"- {p}", file=sys.stderr)
        return 1
    return _run_child(prefix_cmd + [matches[0]] + rest)


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    _delegate_to_real_ros2(argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(USAGE)
        return 0 if argv else 2
    verb, rest = argv[0], argv[1:]
    if verb == "run":
        return cmd_run(rest)
    print(
        f"ros2 {verb}: needs a full ROS 2 Jazzy install (ros2cli); this minimal stand-in provides only 'ros2 run'",
        file=sys.stderr,
    )
    return 1


if __name__ == "__main__":
    sys.exit(main())
