"""Settings loader: Table I and Table II defaults in two files, and one-line ParamsError naming the key or file on
bad input."""

import dataclasses

import pytest
import yaml

from shepherd_core.params import (
    DEFAULT_PARAMS_FILE,
    DEFAULT_TRAINING_FILE,
    Params,
    ParamsError,
    TrainingConfig,
    load_params,
    load_training,
)

# (loader, packaged file, dataclass) of each settings file
FILES = {
    "physics": (load_params, DEFAULT_PARAMS_FILE, Params),
    "training": (load_training, DEFAULT_TRAINING_FILE, TrainingConfig),
}


def _writer(tmp_path, default_file):
    def write(**changes):
        raw = yaml.safe_load(default_file.read_text())
        for key, value in changes.items():
            if value is None:
                raw.pop(key)
            else:
                raw[key] = value
        path = tmp_path / default_file.name
        path.write_text(yaml.safe_dump(raw))
        return path

    return write


@pytest.fixture
def write_params(tmp_path):
    """Write the default shepherd.yaml with some keys changed (value None deletes the key); returns the path."""
    return _writer(tmp_path, DEFAULT_PARAMS_FILE)


@pytest.fixture
def write_training(tmp_path):
    """The same for training.yaml."""
    return _writer(tmp_path, DEFAULT_TRAINING_FILE)


def one_line_error(*args, loader=load_params, **kwargs) -> str:
    with pytest.raises(ParamsError) as info:
        loader(*args, **kwargs)
    message = str(info.value)
    assert "\n" not in message and message
    return message


def test_defaults_hold_table_one():
    p = load_params()
    table_one = dict(
        goal_radius=5.0,
        domain_radius=25.0,
        obstacle_length=10.0,
        obstacle_width=1.0,
        beta=3.0,
        diffusion=0.1,
        interaction_radius=2.5,
        obstacle_activation=3.0,
        herder_speed=8.0,
        target_speed=7.5,
        dt=0.01,
    )
    for key, value in table_one.items():
        assert getattr(p, key) == value, key
    assert isinstance(p.layout_max_tries, int) and isinstance(p.episode_steps_multi, int)


def test_training_defaults_hold_table_two_and_our_choices():
    t = load_training()
    assert (t.k_a, t.k_s, t.k_c) == (0.05, 0.1, 0.02)  # Table II
    assert (t.p_obs, t.cone_scale, t.episode_steps_1h1t, t.effort_scale) == (0.5, 1.0, 2000, 8.0)
    assert isinstance(t.episode_steps_1h1t, int)


@pytest.mark.parametrize("kind", sorted(FILES))
def test_each_file_holds_exactly_its_dataclass_fields(kind):
    _, path, cls = FILES[kind]
    assert set(yaml.safe_load(path.read_text())) == {f.name for f in dataclasses.fields(cls)}


def test_physics_and_training_share_no_key():
    assert not {f.name for f in dataclasses.fields(Params)} & {f.name for f in dataclasses.fields(TrainingConfig)}
    assert DEFAULT_TRAINING_FILE.parent == DEFAULT_PARAMS_FILE.parent


def test_a_training_key_in_the_physics_file_is_rejected_with_a_hint(write_params, write_training):
    message = one_line_error(write_params(k_a=0.05))
    assert "unknown parameter 'k_a'" in message and "training.yaml" in message
    message = one_line_error(write_training(beta=3.0), loader=load_training)
    assert "unknown parameter 'beta'" in message and "shepherd.yaml" in message


def test_overrides_and_replace_are_validated():
    p = load_params(beta=4.0)
    assert p.beta == 4.0
    q = p.replace(diffusion=0.0)
    assert q.diffusion == 0.0 and p.diffusion == 0.1
    with pytest.raises(ParamsError, match="'dt'"):
        p.replace(dt=-1.0)
    with pytest.raises(ParamsError, match="unknown parameter 'bogus'"):
        p.replace(bogus=1.0)
    assert "unknown parameter 'bogus'" in one_line_error(bogus=1.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.beta = 1.0


def test_training_overrides_and_replace_are_validated():
    t = load_training(episode_steps_1h1t=300)
    assert t.episode_steps_1h1t == 300
    u = t.replace(p_obs=1.0)
    assert u.p_obs == 1.0 and t.p_obs == 0.5 and type(u) is TrainingConfig
    with pytest.raises(ParamsError, match="'p_obs'"):
        t.replace(p_obs=1.5)
    with pytest.raises(ParamsError, match="unknown parameter 'beta'"):
        t.replace(beta=3.0)
    assert "'effort_scale'" in one_line_error(loader=load_training, effort_scale=0.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        t.k_a = 1.0


def test_unknown_key(write_params):
    path = write_params(obstacle_gian=3.0)
    message = one_line_error(path)
    assert "obstacle_gian" in message and str(path) in message


def test_missing_key(write_params):
    assert "missing parameter 'beta'" in one_line_error(write_params(beta=None))


@pytest.mark.parametrize(
    "key, value, words",
    [
        ("beta", "three", "must be a number"),
        ("herder_speed", True, "must be a number"),
        ("dt", [0.01], "must be a number"),
        ("layout_max_tries", 2.5, "must be an integer"),
        ("episode_steps_multi", 12.5, "must be an integer"),
        ("diffusion", float("nan"), "must be finite"),
    ],
)
def test_wrong_type(write_params, key, value, words):
    message = one_line_error(write_params(**{key: value}))
    assert f"'{key}'" in message and words in message


@pytest.mark.parametrize(
    "key, value, words",
    [
        ("k_a", "big", "must be a number"),
        ("episode_steps_1h1t", 12.5, "must be an integer"),
        ("k_c", float("inf"), "must be finite"),
    ],
)
def test_wrong_type_in_the_training_file(write_training, key, value, words):
    path = write_training(**{key: value})
    message = one_line_error(path, loader=load_training)
    assert f"'{key}'" in message and words in message and str(path) in message


@pytest.mark.parametrize(
    "key, value",
    [("dt", 2.0), ("dt", 0.0), ("goal_radius", -5.0), ("diffusion", -0.1), ("chi_star", 0.0), ("layout_max_tries", 0)],
)
def test_out_of_range(write_params, key, value):
    message = one_line_error(write_params(**{key: value}))
    assert f"'{key}'" in message and "out of range" in message


@pytest.mark.parametrize(
    "key, value",
    [
        ("p_obs", 1.5),
        ("p_obs", -0.1),
        ("cone_scale", 0.0),
        ("episode_steps_1h1t", 0),
        ("k_s", -1.0),
        ("effort_scale", 0.0),
    ],
)
def test_out_of_range_in_the_training_file(write_training, key, value):
    message = one_line_error(write_training(**{key: value}), loader=load_training)
    assert f"'{key}'" in message and "out of range" in message


def test_missing_training_key(write_training):
    assert "missing parameter 'k_s'" in one_line_error(write_training(k_s=None), loader=load_training)


def test_cross_field_rules(write_params):
    assert "'corner_radius'" in one_line_error(write_params(corner_radius=0.6))
    assert "'goal_radius'" in one_line_error(write_params(goal_radius=30.0))
    assert "'arena_half_width'" in one_line_error(write_params(arena_half_width=20.0))  # walls inside the start disc
    assert load_params().arena_half_width == 0.0  # the paper's unbounded plane


def test_integer_valued_float_is_accepted_for_int_fields(write_params):
    assert load_params(write_params(layout_max_tries=100.0)).layout_max_tries == 100


@pytest.mark.parametrize("kind", sorted(FILES))
def test_malformed_yaml(tmp_path, kind):
    path = tmp_path / "bad.yaml"
    path.write_text("beta: 3.0\ndt: [0.01,\n")
    message = one_line_error(path, loader=FILES[kind][0])
    assert "not valid YAML" in message and str(path) in message


@pytest.mark.parametrize("kind", sorted(FILES))
def test_not_a_mapping_and_empty(tmp_path, kind):
    loader = FILES[kind][0]
    path = tmp_path / "list.yaml"
    path.write_text("- 1\n- 2\n")
    assert "mapping" in one_line_error(path, loader=loader)
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    assert "empty" in one_line_error(empty, loader=loader)


@pytest.mark.parametrize("kind", sorted(FILES))
def test_missing_file(tmp_path, kind):
    path = tmp_path / "nope.yaml"
    message = one_line_error(path, loader=FILES[kind][0])
    assert "cannot read parameter file" in message and str(path) in message
