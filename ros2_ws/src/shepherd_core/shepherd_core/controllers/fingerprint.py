"""The bits of the committed policy on this machine: probe-set actions and one 10H-100T episode.

``python -m shepherd_core.controllers.fingerprint`` prints one JSON object: the sha256 of the
inference kernel's actions on the loader's probe set, the 10H-100T C=3 seed-0 episode record of
the batch evaluator, and what may differ between machines (the numba target, torch's own bits). On any x86-64 CPU
with the pinned numba/llvmlite/numpy it equals ``tests/data/policy_kernel_golden.json`` (the test compiles it for
the baseline x86-64 target and for the host in subprocesses: ``tests/test_policy_kernel.py``).
Regenerate the golden file after a deliberate change of the kernel or the model with
``python -m shepherd_core.controllers.fingerprint --golden > tests/data/policy_kernel_golden.json``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from typing import Any, Sequence

EPISODE = dict(herders=10, targets=100, obstacles=3, seed=0)
"""The closed-loop episode of the fingerprint: the main job's (default idle rule)."""


def actions_sha256(actions) -> str:
    """sha256 of float64 actions (K, 2), C order."""
    import numpy as np

    return hashlib.sha256(np.ascontiguousarray(actions, dtype=np.float64).tobytes()).hexdigest()


def fingerprint(episode: bool = True) -> dict[str, Any]:
    """{"model_sha256", "probe_sha256", "episode" (record or None), "machine"} of the committed model.

    "machine" is what may differ between machines: the numba target and the sha256 of torch's
    own actions on the probe set (the CPU-dependent reference the kernel replaces).
    """
    import numba

    from shepherd_core.controllers.policy import load_policy, probe_observations
    from shepherd_core.evaluation.evaluate import EvalConfig, run_evaluation
    from shepherd_core.params import load_params
    from shepherd_core.paths import default_model_path

    policy = load_policy(default_model_path())
    out: dict[str, Any] = {
        "model_sha256": policy.sha256,
        "probe_sha256": actions_sha256(policy(probe_observations())),
        "episode": None,
    }
    if episode:
        cfg = EvalConfig(**EPISODE, episodes=1, controllers=("policy",), workers=1)
        out["episode"] = run_evaluation(cfg, load_params(), progress=False)["controllers"]["policy"]["episodes"][0]
    out["machine"] = {
        "numba_cpu": numba.config.CPU_NAME or "host",
        "numba_features": numba.config.CPU_FEATURES,
        "torch_probe_sha256": actions_sha256(policy.torch_actions(probe_observations())),
    }
    return out


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m shepherd_core.controllers.fingerprint", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--no-episode", action="store_true", help="only the probe set (seconds)")
    parser.add_argument("--golden", action="store_true", help="leave out the machine-specific entry")
    args = parser.parse_args(argv)
    out = fingerprint(episode=not args.no_episode)
    if args.golden:
        out.pop("machine")
    json.dump(out, sys.stdout, indent=2)
    print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
