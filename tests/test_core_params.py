"""Parameter loader: Table I defaults, and one-line ParamsError naming the key or file on bad input."""
import dataclasses

import pytest
import yaml

from shepherd_core.params import DEFAULT_PARAMS_FILE, Params, ParamsError, load_params


@pytest.fixture
def write_params(tmp_path):
    """Write the default file with some keys changed (value None deletes the key); returns the path."""

    def write(**changes):
        raw = yaml.safe_load(DEFAULT_PARAMS_FILE.read_text())
        for key, value in changes.items():
            if value is None:
                raw.pop(key)
            else:
                raw[key] = value
        path = tmp_path / "params.yaml"
        path.write_text(yaml.safe_dump(raw))
        return path

    return write


def one_line_error(*args, **kwargs) -> str:
    with pytest.raises(ParamsError) as info:
        load_params(*args, **kwargs)
    message = str(info.value)
    assert "\n" not in message and message
    return message


def test_defaults_hold_table_one():
    p = load_params()
    table_one = dict(goal_radius=5.0, domain_radius=25.0, obstacle_length=10.0, obstacle_width=1.0, beta=3.0, diffusion=0.1,
                     interaction_radius=2.5, obstacle_activation=3.0, herder_speed=8.0, target_speed=7.5, dt=0.01)
    for key, value in table_one.items():
        assert getattr(p, key) == value, key
    assert isinstance(p.layout_max_tries, int) and isinstance(p.episode_steps_1h1t, int)
    # Every dataclass field is in the file and vice versa (the loader rejects both mismatches).
    assert set(yaml.safe_load(DEFAULT_PARAMS_FILE.read_text())) == {f.name for f in dataclasses.fields(Params)}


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
        ("episode_steps_1h1t", 12.5, "must be an integer"),
        ("diffusion", float("nan"), "must be finite"),
    ],
)
def test_wrong_type(write_params, key, value, words):
    message = one_line_error(write_params(**{key: value}))
    assert f"'{key}'" in message and words in message


@pytest.mark.parametrize(
    "key, value",
    [("dt", 2.0), ("dt", 0.0), ("p_obs", 1.5), ("goal_radius", -5.0), ("diffusion", -0.1), ("chi_star", 0.0), ("layout_max_tries", 0)],
)
def test_out_of_range(write_params, key, value):
    message = one_line_error(write_params(**{key: value}))
    assert f"'{key}'" in message and "out of range" in message


def test_cross_field_rules(write_params):
    assert "'corner_radius'" in one_line_error(write_params(corner_radius=0.6))
    assert "'goal_radius'" in one_line_error(write_params(goal_radius=30.0))


def test_integer_valued_float_is_accepted_for_int_fields(write_params):
    assert load_params(write_params(layout_max_tries=100.0)).layout_max_tries == 100


def test_malformed_yaml(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("beta: 3.0\ndt: [0.01,\n")
    message = one_line_error(path)
    assert "not valid YAML" in message and str(path) in message


def test_not_a_mapping_and_empty(tmp_path):
    path = tmp_path / "list.yaml"
    path.write_text("- 1\n- 2\n")
    assert "mapping" in one_line_error(path)
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    assert "empty" in one_line_error(empty)


def test_missing_file(tmp_path):
    path = tmp_path / "nope.yaml"
    message = one_line_error(path)
    assert "cannot read parameter file" in message and str(path) in message
