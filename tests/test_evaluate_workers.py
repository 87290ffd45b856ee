"""The evaluator's records depend on the seeds only: not on the worker count or the chunk size."""

import json
import os

from shepherd_core.evaluation.evaluate import DEFAULT_WORKERS, EvalConfig, run_evaluation


def records(report: dict) -> str:
    return json.dumps(report["controllers"]["vortex"]["episodes"], sort_keys=True)


def test_same_episodes_on_any_worker_count_and_chunk(params):
    base = dict(herders=3, targets=10, obstacles=2, episodes=5, seed=21, controllers=("vortex",), max_steps=200)
    one = run_evaluation(EvalConfig(**base, chunk=5, workers=1), params, progress=False)
    two = run_evaluation(EvalConfig(**base, chunk=2, workers=2), params, progress=False)
    assert records(one) == records(two)
    assert [r["seed"] for r in one["controllers"]["vortex"]["episodes"]] == [21, 22, 23, 24, 25]
    assert len({r["mean_path_length"] for r in one["controllers"]["vortex"]["episodes"]}) == 5


def test_default_uses_every_core():
    assert EvalConfig(herders=1, targets=1, obstacles=1, episodes=1).workers == DEFAULT_WORKERS == (os.cpu_count() or 1)
