"""The packed-weights cache of policy files: a second load of the same bytes gives the same kernel
policy without torch; a bad entry, a changed file or an unwritable cache never changes what loads."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from shepherd_core.controllers import policy_cache
from shepherd_core.controllers.policy import PolicyError, export_policy, load_policy, probe_observations
from shepherd_core.learn.networks import ActorCritic

REPO_ROOT = Path(__file__).resolve().parent.parent
FIELDS = ("weights", "biases", "dims", "feature_map", "consts")


@pytest.fixture()
def cache(tmp_path, monkeypatch):
    folder = tmp_path / "cache"
    monkeypatch.setenv("SHEPHERD_CACHE_DIR", str(folder))
    return folder / "policies"


@pytest.fixture()
def model(tmp_path, params):
    path = tmp_path / "model" / "policy.pt"
    torch.manual_seed(4)
    export_policy(ActorCritic(params).actor, params.herder_speed, path, {"note": "test"})
    return path


def same_net(a, b) -> bool:
    return a.stage == b.stage and all(np.array_equal(getattr(a, f), getattr(b, f)) for f in FIELDS)


def test_second_load_comes_from_the_cache_with_the_same_bits(cache, model):
    first = load_policy(model)
    entries = list(cache.glob("*.npz"))
    assert [e.name for e in entries] == [f"{first.sha256}.npz"]
    second = load_policy(model)
    assert second._module is None  # no TorchScript module read
    assert same_net(first.net, second.net)
    obs = probe_observations()
    assert np.array_equal(first(obs), second(obs))
    assert np.array_equal(first.with_command_limit("disc")(obs), second.with_command_limit("disc")(obs))
    # the reference module is read on demand and agrees with the kernel as at the first load
    err, limit = second.probe_error()
    assert err <= limit


def test_a_cached_load_imports_no_torch(cache, model):
    load_policy(model)
    code = (
        "import sys\n"
        "import shepherd_core.evaluation.evaluate\n"
        "from shepherd_core.controllers.policy import load_policy\n"
        f"load_policy({str(model)!r})\n"
        "print('torch' in sys.modules)\n"
    )
    env = dict(os.environ, SHEPHERD_CACHE_DIR=str(cache.parent))
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_a_bad_entry_is_read_again_with_torch_and_rewritten(cache, model):
    good = load_policy(model)
    entry = cache / f"{good.sha256}.npz"
    for bad in (b"not a zip", entry.read_bytes()[:100]):
        entry.write_bytes(bad)
        again = load_policy(model)
        assert again._module is not None  # read with torch
        assert same_net(good.net, again.net)
        assert same_net(good.net, policy_cache.read(good.sha256))


def test_an_entry_of_another_file_is_never_read(cache, model, params):
    first = load_policy(model)
    torch.manual_seed(5)
    export_policy(ActorCritic(params).actor, params.herder_speed, model, {"note": "replaced"})
    second = load_policy(model)
    assert second.sha256 != first.sha256 and second._module is not None
    assert not same_net(first.net, second.net)


def test_the_sidecar_is_checked_against_a_cached_entry(cache, model):
    load_policy(model)
    side = model.with_suffix(".json")
    sidecar = json.loads(side.read_text())
    side.write_text(json.dumps({**sidecar, "input_shape": [-1, 8]}))
    with pytest.raises(PolicyError, match="observation columns"):
        load_policy(model)


def test_an_unwritable_cache_is_skipped(tmp_path, monkeypatch, model):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    monkeypatch.setenv("SHEPHERD_CACHE_DIR", str(blocker))
    first = load_policy(model)
    second = load_policy(model)
    assert second._module is not None and same_net(first.net, second.net)


def test_the_cache_folder_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.delenv("SHEPHERD_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert policy_cache.cache_dir() == tmp_path / "shepherd" / "policies"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert policy_cache.cache_dir() == Path.home() / ".cache" / "shepherd" / "policies"
