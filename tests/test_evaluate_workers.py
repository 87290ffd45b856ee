"""The evaluator's records depend on the seeds only: not on the worker count or the chunk size."""

import json
import os
import subprocess
import sys

from shepherd_core.evaluation import evaluate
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


FORKED = """
import json, sys
from shepherd_core.evaluation import evaluate
from shepherd_core.params import load_params
assert "torch" not in sys.modules and evaluate._start_method() == "fork"
base = dict(herders=3, targets=10, obstacles=2, episodes=4, seed=5, controllers=("vortex",), max_steps=150)
out = [evaluate.run_evaluation(evaluate.EvalConfig(**base, chunk=2, workers=w), load_params(), progress=False)
       for w in (1, 2)]
print(json.dumps([o["controllers"]["vortex"]["episodes"] for o in out], sort_keys=True))
"""


def test_forked_workers_give_the_same_records():
    """A process without torch forks its workers (no second start of the imports and kernels): the records equal
    one process's."""
    done = subprocess.run([sys.executable, "-c", FORKED], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    one, two = json.loads(done.stdout.splitlines()[-1])
    assert one == two and len(one) == 4


def test_workers_spawn_once_torch_is_imported(monkeypatch):
    monkeypatch.setitem(sys.modules, "torch", object())
    assert evaluate._start_method() == "spawn"
