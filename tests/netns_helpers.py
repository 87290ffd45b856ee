"""Private "hosts" for the multi-host tests: Linux network namespaces joined by one bridge.

Not a test module (no test_ prefix). ``Lan(["world", "a", "b"])`` creates, as root,
- a hub namespace holding a bridge ``br0`` (multicast snooping off, so SPDP multicast floods),
- one namespace per host, each with ``lo`` up and a veth ``eth0`` into the hub's bridge, address
  ``10.213.<net>.<i+1>/24`` (i: the host's index) and a route for multicast (224.0.0.0/4) on it;
  with ``multicast=False`` the bridge forwards no multicast between hosts (``mcast_flood off`` on
  every port, snooping off), like a network that drops multicast: processes in different
  namespaces can then discover each other only through a discovery server.
Every interface lives inside a namespace this class made: nothing in the caller's namespace is
created or changed, and packets can only reach the other namespaces of the same Lan.
``close()`` deletes the namespaces (their veths and the bridge go with them); use it as a
context manager so that happens on failure too.

Also usable by hand (root): ``python tests/netns_helpers.py up [--no-multicast] world a b`` prints
the names and addresses and waits for Ctrl-C (or SIGTERM/SIGHUP), then tears everything down
(scripts/netns_demo uses it).
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import itertools
import time

_serial = itertools.count()


class NetnsUnavailable(RuntimeError):
    """Namespaces cannot be made here (not root, no ``ip``, or the kernel refuses); the reason."""


def _ip(*args: str) -> None:
    proc = subprocess.run(["ip", *args], capture_output=True, text=True, timeout=20)
    if proc.returncode != 0:
        raise NetnsUnavailable(f"`ip {' '.join(args)}` failed: {proc.stderr.strip() or proc.returncode}")


def netns_unavailable_reason() -> str | None:
    """None when a network namespace can be created and deleted here, else why not (one line)."""
    if shutil.which("ip") is None:
        return "no `ip` command (iproute2) on PATH"
    if os.geteuid() != 0:
        return f"network namespaces need root (euid {os.geteuid()})"
    name = f"shp{os.getpid()}probe"
    try:
        _ip("netns", "add", name)
    except NetnsUnavailable as exc:
        return str(exc)
    finally:
        subprocess.run(["ip", "netns", "del", name], capture_output=True, timeout=20)
    return None


class Lan:
    """Namespaces ``hosts`` on one private /24 behind a bridge; ``addr[host]``, ``ns[host]``, ``exec()``."""

    def __init__(self, hosts: list[str], net: int = 0, tag: str | None = None, multicast: bool = True) -> None:
        self.multicast = multicast
        tag = tag or f"shp{os.getpid()}" + (f"n{n}" if (n := next(_serial)) else "")
        self.hub = f"{tag}_hub"
        self.ns = {h: f"{tag}_{h}" for h in hosts}
        self.addr = {h: f"10.213.{net}.{i + 1}" for i, h in enumerate(hosts)}
        self._made: list[str] = []
        try:
            self._build()
        except BaseException:
            self.close()
            raise

    def _add_ns(self, name: str) -> None:
        _ip("netns", "add", name)
        self._made.append(name)
        _ip("-n", name, "link", "set", "lo", "up")

    def _build(self) -> None:
        self._add_ns(self.hub)
        _ip("-n", self.hub, "link", "add", "br0", "type", "bridge", "mcast_snooping", "0")
        _ip("-n", self.hub, "link", "set", "br0", "up")
        for i, (host, name) in enumerate(self.ns.items()):
            self._add_ns(name)
            port = f"p{i}"
            _ip("-n", self.hub, "link", "add", port, "type", "veth", "peer", "name", "eth0", "netns", name)
            _ip("-n", self.hub, "link", "set", port, "master", "br0", "up")
            _ip("-n", name, "addr", "add", f"{self.addr[host]}/24", "dev", "eth0")
            _ip("-n", name, "link", "set", "eth0", "up")
            _ip("-n", name, "route", "add", "224.0.0.0/4", "dev", "eth0")
            if not self.multicast:
                _ip("-n", self.hub, "link", "set", port, "type", "bridge_slave", "mcast_flood", "off")

    def exec(self, host: str, cmd: list[str]) -> list[str]:
        """``cmd`` run inside ``host``'s namespace (ip netns exec execs it: the pid is the command's)."""
        return ["ip", "netns", "exec", self.ns[host], *cmd]

    def counters(self, host: str) -> dict[str, int]:
        """Bytes and packets ``host``'s eth0 has sent and received so far."""
        base = "/sys/class/net/eth0/statistics"
        out = subprocess.run(
            self.exec(host, ["sh", "-c", f"cat {base}/rx_bytes {base}/tx_bytes {base}/rx_packets {base}/tx_packets"]),
            capture_output=True,
            text=True,
            timeout=20,
            check=True,
        ).stdout.split()
        return dict(zip(("rx_bytes", "tx_bytes", "rx_packets", "tx_packets"), map(int, out)))

    def close(self) -> None:
        """Delete every namespace made (veths and the bridge with them); safe to call twice."""
        while self._made:
            subprocess.run(["ip", "netns", "del", self._made.pop()], capture_output=True, timeout=20)

    def __enter__(self) -> "Lan":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def main(argv: list[str]) -> int:
    multicast = "--no-multicast" not in argv
    argv = [a for a in argv if a != "--no-multicast"]
    if len(argv) < 2 or argv[0] != "up":
        print(
            "usage: netns_helpers.py up [--no-multicast] HOST [HOST...]  (root; Ctrl-C or SIGTERM tears down)",
            file=sys.stderr,
        )
        return 2
    reason = netns_unavailable_reason()
    if reason:
        print(f"netns_helpers: error: {reason}", file=sys.stderr)
        return 2

    def stop(signum, _frame):
        raise KeyboardInterrupt

    for sig in (signal.SIGTERM, signal.SIGHUP, signal.SIGINT):
        signal.signal(sig, stop)  # SIGINT too: a background job may start with it ignored
    with Lan(argv[1:], multicast=multicast) as lan:
        for host in argv[1:]:
            print(
                f"{host}: namespace {lan.ns[host]}, eth0 {lan.addr[host]}/24  (run: ip netns exec {lan.ns[host]} CMD)",
                flush=True,
            )
        try:
            while True:
                time.sleep(3600)
        except KeyboardInterrupt:
            pass
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
