"""Model cards of the policies in models/: every figure from the model's sidecar and its records."""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from pathlib import Path

import records as r

CARDS = {
    "driving_policy": {
        "use": "the default of every command (`scripts/run_main`, `scripts/evaluate`, the herder node's `model_path`)",
        "physics": "config/shepherd.yaml (the paper's Table I)",
        "training_logs": "results/training/recipe2",
        "validation": "results/1h1t/episodes.json",
        "heldout": "results/1h1t_heldout/episodes.json",
    },
    "driving_policy_sincro": {
        "use": "the herdability maps in the SINCRO group's setting (`--model models/driving_policy_sincro.pt`)",
        "physics": "config/sincro_open_field.yaml (D = 1, dt = 0.05, walls at +-25)",
        "training_logs": "results/open_field/sincro_model/training",
        "validation": "results/open_field/sincro_model/1h1t/episodes.json",
        "heldout": None,
    },
}


def card(name: str, base: str) -> str:
    info = CARDS[name]
    side = r.json_file(f"models/{name}.json")
    pt = r.path(f"models/{name}.pt")
    ppo = side["ppo"]
    val = r.report(info["validation"])["controllers"]
    rows = [
        [
            "file",
            f"{r.link(f'models/{name}.pt', base=base)} ({pt.stat().st_size / 1024:.0f} KiB), "
            f"sidecar {r.link(f'models/{name}.json', base=base)}",
        ],
        ["sha256", f"`{hashlib.sha256(pt.read_bytes()).hexdigest()}`"],
        ["used by", info["use"]],
        ["physics", info["physics"]],
        [
            "network",
            f"{ppo['hidden_layers']} x {ppo['hidden_units']} ReLU, "
            f"observation `{ppo['obs_features']}` {side['input_shape'][1]} features, "
            f"action {side['output_shape'][1]} (scaled by {side['action_scale']:g} = v_H)",
        ],
        [
            "training",
            f"`{side['training_command']}`: seed {side['seed']}, {side['env_steps']:.3g} env steps, "
            f"{side['train_wall_s']:.0f} s of "
            f"training wall time, snapshot `{side['snapshot']}`; logs {r.link(info['training_logs'] + '/', base=base)}",
        ],
    ]
    for label, rel in (("1H-1T validation", info["validation"]), ("1H-1T held-out", info["heldout"])):
        if rel is None:
            continue
        ctrl = r.report(rel)["controllers"] if rel != info["validation"] else val
        summ = {k: v["summary"] for k, v in ctrl.items()}
        seeds = r.seeds(ctrl["policy"]["episodes"])
        rows.append(
            [
                label,
                f"seeds {seeds}: policy {r.rate(summ['policy']['successes'], summ['policy']['episodes'])}, t_g "
                f"{r.stat(summ['policy']['t_g_s'], 2)} s; "
                f"vortex {r.rate(summ['vortex']['successes'], summ['vortex']['episodes'])} "
                f"({r.link(rel, base=base)}; {r.link(str(Path(rel).parent) + '/', 'summary and figures', base)})",
            ]
        )
    return r.table(["", ""], rows)


TABLES: dict[str, Callable[[str], str]] = {
    "model_card_default": lambda base: card("driving_policy", base),
    "model_card_sincro": lambda base: card("driving_policy_sincro", base),
}
