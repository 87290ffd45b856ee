"""The multi-agent env (shepherd_core.marl): PettingZoo's own conformance tests, a batch equal to separate
envs bit for bit, the committed rule in the env equal to the evaluator, lost herders, bad arguments."""

import warnings

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test, parallel_seed_test, render_test

from shepherd_core import registry
from shepherd_core.evaluation.evaluate import EvalConfig, run_chunk
from shepherd_core.marl import herding_v0
from shepherd_core.marl.settings import load_marl
from shepherd_core.marl.spaces import observation_size

SMALL = {"herders": 3, "targets": 6, "obstacles": 1}


def _random_actions(rng, batch, steps):
    """(steps, B, N, 2) uniform actions inside the batch's action space."""
    high = batch.action_space.high.astype(float)
    return rng.uniform(-high, high, (steps, batch.size, batch.shape[0], 2))


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_parallel_api_test_passes():
    parallel_api_test(herding_v0.parallel_env(), num_cycles=300)


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_parallel_api_test_passes_with_lost_herders_and_unicycles():
    env = herding_v0.parallel_env(**SMALL, kill=2, kill_at=0.5, herder_model="unicycle")
    parallel_api_test(env, num_cycles=100)


def test_parallel_seed_test_passes():
    parallel_seed_test(lambda: herding_v0.parallel_env(**SMALL), num_cycles=100)


def test_render_test_passes_rgb_array():
    # render_test first builds the env with render_mode="human", a mode it then does not test (the
    # env's metadata lists rgb_array only): that construction gets no render mode
    def make(render_mode=None):
        return herding_v0.env(**SMALL, render_mode=None if render_mode == "human" else render_mode)

    render_test(make)
    env = herding_v0.parallel_env(**SMALL, render_mode="rgb_array")
    env.reset(seed=3)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3


@pytest.mark.parametrize("options", [{}, {"herder_model": "unicycle", "kill": 1, "kill_at": 0.3}, {"obstacles": 0}])
def test_a_batch_equals_separate_parallel_envs_bit_for_bit(options):
    kwargs = {**SMALL, **options}
    seeds, steps = [5, 11, 2], 60
    batch = herding_v0.batch_env(**kwargs)
    batch.reset(seeds)
    actions = _random_actions(np.random.default_rng(0), batch, steps)
    envs = [herding_v0.parallel_env(**kwargs) for _ in seeds]
    firsts = [e.reset(seed=s)[0] for e, s in zip(envs, seeds)]
    for b, first in enumerate(firsts):
        for agent, obs in first.items():
            assert np.array_equal(obs, batch.obs[b, int(agent.split("_")[1])])
    for t in range(steps):
        result = batch.step(actions[t])
        for b, env in enumerate(envs):
            acts = {a: actions[t, b, env._index[a]] for a in env.agents}
            obs, rew, term, trunc, _ = env.step(acts)
            for agent in obs:
                j = env._index[agent]
                assert np.array_equal(obs[agent], result.obs[b, j])
                assert rew[agent] == result.reward[b, j]
                assert term[agent] == result.terminated[b, j] and trunc[agent] == result.truncated[b, j]
            assert env.agents == [a for a in env.possible_agents if result.alive[b, env._index[a]]]
    assert np.array_equal(batch.sim.herders, np.concatenate([e.batch.sim.herders for e in envs]))


def _evaluator(params, cfg):
    controller = registry.make_controller("policy", params, cfg.model, cfg.command_limit(params))[0]
    records, infeasible = run_chunk(params, cfg, cfg.seeds, controller)
    assert not infeasible
    return {r["seed"]: (r["success"], r["gathering_time"], r["steps"]) for r in records}


@pytest.mark.slow
def test_the_rule_in_the_batched_env_equals_the_evaluator_10h100t(params):
    cfg = EvalConfig(10, 100, 3, 20, controllers=("policy",), workers=1, chunk=20)
    batch = herding_v0.batch_env(10, 100, 3, params=params)
    batch.reset(cfg.seeds)
    while not batch.done.all():
        batch.step(batch.rule_actions())
    env = {s: batch.info(b) for b, s in enumerate(cfg.seeds)}
    ours = {s: (i["t_g"] is not None, i["t_g"], i["steps"]) for s, i in env.items()}
    assert ours == _evaluator(params, cfg)


@pytest.mark.slow
@pytest.mark.parametrize(
    "options",
    [{}, {"kill": 1, "kill_at": 2.0, "sensing_radius": 30.0}, {"herder_model": "unicycle"}],
)
def test_the_rule_as_a_pettingzoo_policy_equals_the_evaluator(params, options):
    flags = {k: v for k, v in options.items() if k != "sensing_radius"}
    cfg = EvalConfig(
        3,
        6,
        1,
        2,
        seed=7,
        controllers=("policy",),
        workers=1,
        chunk=2,
        max_steps=3000,
        sensing_radius=options.get("sensing_radius"),
        **flags,
    )
    physics = cfg.physics(params)
    want = _evaluator(physics, cfg)
    config = load_marl(max_steps=3000)
    for seed in cfg.seeds:
        env = herding_v0.parallel_env(3, 6, 1, params=params, config=config, **options)
        env.reset(seed=seed)
        info = None
        while env.agents:
            _, _, _, _, infos = env.step(env.rule_actions())
            info = next(iter(infos.values()))
        assert (info["t_g"] is not None, info["t_g"], info["steps"]) == want[seed]


def test_lost_herders_terminate_once_and_leave_the_agents():
    env = herding_v0.parallel_env(**SMALL, kill=2, kill_at=0.05)
    env.reset(seed=1)
    lost = set()
    for _ in range(10):
        _, _, term, trunc, _ = env.step({a: env.action_space(a).sample() for a in env.agents})
        lost |= {a for a, t in term.items() if t}
    assert len(lost) == 2 and len(env.agents) == 1 and not lost & set(env.agents)


def test_team_reward_is_the_change_in_chi_less_the_time_penalty(params):
    config = load_marl()
    batch = herding_v0.batch_env(**SMALL, params=params, config=config)
    batch.reset([4])
    chi = batch.sim.chi.copy()
    result = batch.step(np.zeros((1, 3, 2)))
    team = config.chi_gain * (batch.sim.chi - chi) - config.time_penalty * params.dt
    assert np.all(result.reward == team[:, None])


def test_observation_layout_and_space(params):
    config = load_marl()
    env = herding_v0.parallel_env(**SMALL, params=params)
    obs, infos = env.reset(seed=0)
    size = observation_size(config, False)
    assert size == 7 + 3 * config.observed_targets + 3 * config.observed_herders
    for agent, o in obs.items():
        assert o.shape == (size,) and o.dtype == np.float32 and env.observation_space(agent).contains(o)
        j = env._index[agent]
        assert np.allclose(o[:2], env.batch.sim.herders[0, j] / params.domain_radius)
        masks = o[7 + 2 * config.observed_targets : 7 + 3 * config.observed_targets]
        assert masks.sum() == min(config.observed_targets, SMALL["targets"])
        assert o[-config.observed_herders :].sum() == SMALL["herders"] - 1
        assert infos[agent]["t_g"] is None and infos[agent]["chi"] == env.batch.sim.chi[0]


def test_a_sensing_radius_limits_what_is_observed():
    env = herding_v0.parallel_env(**SMALL, sensing_radius=1e-3)
    obs, _ = env.reset(seed=0)
    for o in obs.values():
        assert o[2] == 0.0 and not o[7:].any()  # no target, no neighbour sensed


def test_an_unseeded_reset_takes_the_next_seed():
    env = herding_v0.parallel_env(**SMALL)
    env.reset(seed=41)
    second, _ = env.reset()
    fresh = herding_v0.parallel_env(**SMALL)
    third, _ = fresh.reset(seed=42)
    assert env.seed == 42 and all(np.array_equal(second[a], third[a]) for a in second)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"kill": 5}, "kill must be in"),
        ({"revive_at": 20.0, "kill": 1}, "revive_at"),
        ({"sensing_radius": 0.0}, "sensing_radius"),
        ({"render_mode": "human"}, "render_mode"),
        ({"herders": 0}, "herders N"),
    ],
)
def test_bad_arguments_are_one_line_errors(kwargs, match):
    with pytest.raises(ValueError, match=match) as err:
        herding_v0.parallel_env(**{**SMALL, **kwargs})
    assert "\n" not in str(err.value)


def test_actions_of_the_wrong_shape_are_refused():
    batch = herding_v0.batch_env(**SMALL)
    batch.reset([0, 1])
    with pytest.raises(ValueError, match="actions have shape"):
        batch.step(np.zeros((2, 2, 2)))


def test_reset_rows_restarts_only_those_episodes():
    batch = herding_v0.batch_env(**SMALL)
    batch.reset([0, 1])
    rng = np.random.default_rng(2)
    for a in _random_actions(rng, batch, 5):
        batch.step(a)
    other = batch.sim.herders[0].copy()
    batch.reset_rows(np.array([1]), [9])
    alone = herding_v0.batch_env(**SMALL)
    alone.reset([9])
    assert np.array_equal(batch.obs[1], alone.obs[0]) and np.array_equal(batch.sim.herders[0], other)


def test_aec_env_runs(recwarn):
    warnings.simplefilter("ignore")
    env = herding_v0.env(**SMALL)
    env.reset(seed=0)
    for agent in env.agent_iter(12):
        _, _, term, trunc, _ = env.last()
        env.step(None if term or trunc else env.action_space(agent).sample())


@pytest.mark.parametrize("xi", [None, 25.0])
def test_the_nearest_targets_and_herders_are_a_brute_force_ranking(params, xi):
    config = load_marl()
    batch = herding_v0.batch_env(5, 40, 2, params=params, sensing_radius=xi)
    batch.reset([3, 8])
    for a in _random_actions(np.random.default_rng(1), batch, 20):
        batch.step(a)
    h, t, r = batch.sim.herders, batch.sim.targets, params.domain_radius
    k_t, k_h = config.observed_targets, config.observed_herders
    for points, k, start, skip in ((t, k_t, 7, False), (h, k_h, 7 + 3 * k_t, True)):
        d2 = ((points[:, None] - h[:, :, None]) ** 2).sum(-1)
        if skip:
            d2[:, np.arange(5), np.arange(5)] = np.inf
        if xi is not None:
            d2[d2 > xi * xi] = np.inf
        order = np.argsort(d2, axis=-1, kind="stable")[..., :k]
        valid = np.take_along_axis(d2, order, -1) < np.inf
        rel = np.take_along_axis(points[:, None], order[..., None], 2) - h[:, :, None]
        want = np.where(valid[..., None], rel * (1.0 / r), 0.0).astype(np.float32).reshape(2, 5, -1)
        assert np.array_equal(batch.obs[..., start : start + 2 * k], want)
        assert np.array_equal(batch.obs[..., start + 2 * k : start + 3 * k], valid.astype(np.float32))


def test_per_agent_terms_are_eq_9s_on_the_herders_own_target(params):
    config = load_marl(approach_gain=0.5, goal_gain=0.25)
    batch = herding_v0.batch_env(**SMALL, params=params, config=config)
    batch.reset([4])
    chi = batch.sim.chi.copy()
    result = batch.step(np.zeros((1, 3, 2)))
    team = config.chi_gain * (batch.sim.chi - chi) - config.time_penalty * params.dt
    r = params.domain_radius
    h, offset = batch.obs[0, :, 0:2].astype(float), batch.obs[0, :, 3:5].astype(float)
    target = h + offset
    outside = np.maximum(np.hypot(*target.T) - params.goal_radius / r, 0.0)
    want = team[0] - np.where(batch.has_target[0], 0.5 * np.hypot(*offset.T) + 0.25 * outside, 0.0)
    assert batch.has_target[0].any() and np.allclose(result.reward[0], want, rtol=0, atol=1e-12)
