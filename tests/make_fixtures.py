"""Write the small fixtures under tests/data/ from the committed results (tests never read results/).

The records may be stored as ``.json.gz`` (``record_files.read_json`` reads either).

``python tests/make_fixtures.py`` after regenerating the records they copy:
  committed_records.json   the 1H-1T validation records the regression tests replay (policy seeds
                           0..49 and two failures, vortex seeds 0..19 and two failures), their
                           setup, and the 10H-100T C=3 seed-0 record of the paper-rule evaluation;
  recipe2_config.json      the committed model's training run configuration (its config.json).
"""

from __future__ import annotations

import json
from pathlib import Path

from shepherd_core.evaluation.record_files import read_json

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data"
VALIDATION = ROOT / "results" / "1h1t" / "episodes.json"
MULTI = ROOT / "results" / "multi" / "paper_10h100t_ppo" / "results.json"
RUN_CONFIG = ROOT / "results" / "training" / "recipe2" / "config.json"
REPLAYED = {"policy": 50, "vortex": 20}  # first seeds replayed per controller (plus two failures each)


def validation_records() -> dict:
    report = read_json(VALIDATION)
    out = {
        "model_sha256": report["model"]["sha256"],
        "p_obs": report["setup"]["p_obs"],
        "max_steps": report["setup"]["max_steps"],
        "source": str(VALIDATION.relative_to(ROOT)),
    }
    for name, first in REPLAYED.items():
        ctrl = report["controllers"][name]
        seeds = list(range(first)) + ctrl["summary"]["failed_seeds"][:2]
        records = {r["seed"]: r for r in ctrl["episodes"]}
        out[name] = [records[s] for s in seeds]
    return out


def main() -> None:
    multi = read_json(MULTI)
    policy = multi["controllers"]["policy"]
    fixture = {
        "validation_1h1t": validation_records(),
        "paper_10h100t_seed0": {
            "model_sha256": policy["model"]["sha256"],
            "max_steps": multi["setup"]["max_steps"],
            "idle_behavior": multi["setup"]["herding"]["idle_behavior"],
            "record": policy["episodes"][0],
            "source": str(MULTI.relative_to(ROOT)),
        },
    }
    DATA.mkdir(exist_ok=True)
    (DATA / "committed_records.json").write_text(json.dumps(fixture, indent=1) + "\n")
    (DATA / "recipe2_config.json").write_text(RUN_CONFIG.read_text())
    print(f"wrote {DATA / 'committed_records.json'} and {DATA / 'recipe2_config.json'}")


if __name__ == "__main__":
    main()
