"""The trainer with the critic's minibatch passes in a second thread gives the bits of the one-thread trainer."""

import dataclasses

import pytest
import torch

from shepherd_core.learn.networks import ActorCritic
from shepherd_core.learn.ppo import train
from shepherd_core.learn.ppo_config import PPOConfig, preset
from shepherd_core.learn.update import RolloutBatch, agent_optimizer, ppo_update
from shepherd_core.params import load_params, load_training


SMALL = dict(num_envs=16, num_steps=32, num_minibatches=4, update_epochs=2)


def _agent(cfg: PPOConfig) -> ActorCritic:
    """The agent of ``cfg``'s architecture as seed 0 makes it."""
    torch.manual_seed(0)
    return ActorCritic(load_params(), cfg.hidden_layers, cfg.hidden_units, cfg.obs_features)


def _rollout(n: int, idle: bool = False) -> RolloutBatch:
    """A seeded synthetic rollout of ``n`` rows; ``idle``: every third row idle (a fleet's waiting herders)."""
    g = torch.Generator().manual_seed(1)
    acting = torch.ones(n, dtype=torch.bool)
    if idle:
        acting[::3] = False
    batch = RolloutBatch(*(torch.randn(*s, generator=g) for s in ((n, 6), (n, 2), (n,), (n,), (n,))), acting)
    return dataclasses.replace(batch, obs=batch.obs * 10, logp=batch.logp - 2)


def _updated(critic_thread: bool, idle: bool, fused: bool) -> tuple[list[torch.Tensor], tuple]:
    """The parameters and the stats after two small updates of seed 0 on a seeded synthetic rollout
    (drawn as experiments/speed/update_profile.setup draws its own, which must also run on older trees)."""
    # fused: the steps apart, the critic's 3 epochs to the actor's 2 (the quick preset's extra critic epochs)
    cfg = dataclasses.replace(preset("quick"), critic_thread=critic_thread, critic_epochs=3 if fused else 0, **SMALL)
    agent = _agent(cfg)
    flat, opt = agent_optimizer(agent, cfg.learning_rate, fused)
    batch = _rollout(cfg.batch_size, idle)
    stats = [ppo_update(agent, opt, cfg, batch, 0.01, flat) for _ in range(2)]
    return [p.detach().clone() for p in agent.parameters()], tuple(
        (s.pg_loss, s.v_loss, s.entropy, tuple(s.kls), tuple(s.clip_fracs)) for s in stats
    )


@pytest.mark.parametrize("idle", [False, True])
@pytest.mark.parametrize("fused", [False, True])
def test_critic_thread_gives_the_same_parameters_and_stats(idle, fused):
    params_one, stats_one = _updated(False, idle, fused)
    params_two, stats_two = _updated(True, idle, fused)
    assert all(torch.equal(a, b) for a, b in zip(params_one, params_two))
    assert stats_one == stats_two
    # the update moved the parameters (the comparison is not of two untouched networks)
    fresh = _agent(dataclasses.replace(preset("quick"), critic_epochs=0, **SMALL))
    assert not all(torch.equal(a, b) for a, b in zip(fresh.parameters(), params_one))


@pytest.mark.parametrize("rollout, fused", [("kernel", False), ("torch", False), ("kernel", True)])
def test_training_with_the_critic_thread_is_the_same_run(tmp_path, rollout, fused):
    """The critic's passes in the worker thread (unfused Adam), or its whole sequence of steps (fused)."""
    tiny = dict(num_envs=4, num_steps=32, num_minibatches=2, update_epochs=2, seed=3, polish_steps=0, fused_adam=fused)
    params, training = load_params(), load_training(episode_steps_1h1t=300)
    runs = [
        train(
            PPOConfig(total_steps=3 * 128, rollout=rollout, critic_thread=on, **tiny),
            tmp_path / str(on),
            params,
            training,
            progress=False,
        )
        for on in (False, True)
    ]
    for (name, a), (_, b) in zip(runs[0].state_dict().items(), runs[1].state_dict().items()):
        assert torch.equal(a, b), name

    def logged(run: str) -> list[list[str]]:  # progress.csv but for the wall and steps/s columns
        rows = (tmp_path / run / "progress.csv").read_text().splitlines()
        return [r.split(",")[:2] + r.split(",")[4:] for r in rows]

    assert logged("False") == logged("True")


@pytest.mark.parametrize("fused", [False, True])
def test_a_forked_child_trains_with_a_critic_thread_of_its_own(fused):
    """After the parent made its critic thread, a forked child's update does not wait on a thread it lacks."""
    import multiprocessing

    _updated(True, False, fused)  # the parent's thread exists now
    ctx = multiprocessing.get_context("fork")
    with ctx.Pool(1) as pool:
        child = pool.apply_async(_child_update, (fused,)).get(timeout=60)
    assert child == _child_update(fused)


def _child_update(fused: bool) -> list[list[float]]:
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # one torch thread, as the trainer runs (and no OpenMP team in a forked child)
    try:
        params, _ = _updated(True, True, fused)
    finally:
        torch.set_num_threads(threads)
    return [p.reshape(-1)[:4].tolist() for p in params]


def _apart_update(**extra) -> tuple[ActorCritic, torch.optim.Optimizer]:
    """Two small updates (fused Adam, the critic thread: the steps apart) of seed 0 with ``extra`` config fields
    (the critic's epochs the actor's unless ``extra`` sets them)."""
    cfg = dataclasses.replace(preset("quick"), critic_thread=True, **SMALL, **(dict(critic_epochs=0) | extra))
    agent = _agent(cfg)
    flat, opt = agent_optimizer(agent, cfg.learning_rate, True)
    batch = _rollout(cfg.batch_size)
    for _ in range(2):
        ppo_update(agent, opt, cfg, batch, 0.01, flat)
    return agent, opt


def test_critic_epochs_step_the_critic_alone_more_often():
    agent, opt = _apart_update(critic_epochs=3)
    steps = {id(p): int(opt.state[p]["step"]) for p in agent.parameters()}
    per_update = SMALL["num_minibatches"]
    assert {steps[id(p)] for p in agent.critic.parameters()} == {2 * 3 * per_update}
    assert {steps[id(p)] for p in agent.actor.parameters()} == {2 * SMALL["update_epochs"] * per_update}
    # critic_epochs equal to update_epochs is the default's run
    same, _ = _apart_update(critic_epochs=SMALL["update_epochs"])
    default, _ = _apart_update()
    assert all(torch.equal(a, b) for a, b in zip(same.parameters(), default.parameters()))


def test_critic_epochs_need_the_steps_apart():
    cfg = dataclasses.replace(preset("fast"), critic_epochs=6, **SMALL)  # the unfused Adam: one step for both
    agent = _agent(cfg)
    flat, opt = agent_optimizer(agent, cfg.learning_rate, False)
    batch = _rollout(cfg.batch_size)
    with pytest.raises(ValueError, match="critic_epochs"):
        ppo_update(agent, opt, cfg, batch, 0.01, flat)


def test_the_trainer_refuses_critic_epochs_without_the_steps_apart(tmp_path, capsys):
    from shepherd_core.learn.ppo import main

    assert main(["--preset", "fast", "--critic-epochs", "6", "--run-dir", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--critic-epochs 6 needs" in err[0]
    assert not (tmp_path / "run").exists()
