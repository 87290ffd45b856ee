"""SIGKILL the recorder of a real run mid-episode, then see what analyze and recover make of the bag.

Runs the launcher (10H-100T lockstep policy, seed 0, --no-animate) into OUT/run on a reserved
domain, SIGKILLs the recorder process once its MCAP file holds --kill-at-bytes, lets the run
finish, and prints the kill time (time.time_ns()) and the launcher's exit code. Then:
scripts/analyze OUT/run/bag --no-plots; scripts/recover OUT/run/bag.
Usage: python bench/recorder_sigkill.py [--out /tmp/fkill] [--kill-at-bytes 3000000]
"""

import argparse
import os
import signal
import subprocess
import sys
import time
from pathlib import Path


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="/tmp/fkill")
    ap.add_argument("--kill-at-bytes", type=int, default=3_000_000)
    args = ap.parse_args()
    from domain_coordinator import domain_id

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    bag = out / "run" / "bag"
    with domain_id() as did:
        t0 = time.monotonic()
        launcher = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "shepherd_bringup.launcher",
                "--herders",
                "10",
                "--targets",
                "100",
                "--seed",
                "0",
                "--controller",
                "policy",
                "--out",
                str(out / "run"),
                "--domain-id",
                str(did),
                "--no-animate",
            ],
            stdout=open(out / "launcher.log", "w"),
            stderr=subprocess.STDOUT,
        )
        while time.monotonic() - t0 < 300 and not any(
            f.stat().st_size > args.kill_at_bytes for f in bag.glob("*.mcap")
        ):
            time.sleep(0.2)
        pids = subprocess.run(
            ["pgrep", "-f", f"lib/shepherd_bag/recorder .*output_dir:={bag}"], capture_output=True, text=True
        ).stdout.split()
        if not pids:
            print("no recorder process found", file=sys.stderr)
            return 1
        os.kill(int(pids[0]), signal.SIGKILL)
        print(
            f"killed recorder pid {pids[0]} at time_ns {time.time_ns()} after {time.monotonic() - t0:.1f} s", flush=True
        )
        launcher.wait(600)
        print(f"launcher exit {launcher.returncode}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
