"""learn/group_adam.py: fused Adam steps of one network at a time equal torch's fused step over all layers."""

import pytest
import torch

from shepherd_core.learn.group_adam import GroupSteps
from shepherd_core.learn.networks import ActorCritic
from shepherd_core.learn.update import ACTOR, CRITIC, network_groups
from shepherd_core.params import load_params


def _agent() -> ActorCritic:
    torch.manual_seed(0)
    return ActorCritic(load_params())


def _gradients(agent: ActorCritic, step: int) -> None:
    """Seeded gradients of every parameter, different at every step."""
    g = torch.Generator().manual_seed(100 + step)
    for p in agent.parameters():
        p.grad = torch.randn(p.shape, generator=g) * (1.0 + step)


def test_group_steps_give_the_bits_of_one_fused_step_over_all_layers():
    ref, mine = _agent(), _agent()
    adam_ref = torch.optim.Adam(ref.parameters(), lr=3e-4, eps=1e-5, fused=True)
    adam = torch.optim.Adam(mine.parameters(), lr=3e-4, eps=1e-5, fused=True)
    steps = GroupSteps(adam, network_groups(mine))
    for step in range(3):
        _gradients(ref, step)
        _gradients(mine, step)
        adam_ref.param_groups[0]["lr"] = adam.param_groups[0]["lr"] = 3e-4 * (1.0 - 0.2 * step)  # annealed
        adam_ref.step()
        steps.step(CRITIC)  # the groups in either order
        steps.step(ACTOR)
        assert all(torch.equal(a, b) for a, b in zip(ref.parameters(), mine.parameters()))
    # the state lives in the optimizer: it saves and resumes as torch's own
    saved, saved_ref = adam.state_dict(), adam_ref.state_dict()
    assert saved["param_groups"] == saved_ref["param_groups"]
    for k, s in saved_ref["state"].items():
        assert all(torch.equal(s[name], saved["state"][k][name]) for name in ("step", "exp_avg", "exp_avg_sq"))
    again = _agent()
    for p, q in zip(again.parameters(), mine.parameters()):
        p.data.copy_(q.data)
    resumed = torch.optim.Adam(again.parameters(), lr=3e-4, eps=1e-5, fused=True)
    resumed.load_state_dict(saved)
    _gradients(ref, 3)
    _gradients(again, 3)
    adam_ref.step()
    resumed_steps = GroupSteps(resumed, network_groups(again))
    resumed_steps.step(ACTOR)
    resumed_steps.step(CRITIC)
    assert all(torch.equal(a, b) for a, b in zip(ref.parameters(), again.parameters()))


def test_a_parameter_without_a_gradient_is_left_alone():
    agent = _agent()
    adam = torch.optim.Adam(agent.parameters(), lr=1e-3, fused=True)
    _gradients(agent, 0)
    agent.log_std.grad = None  # a fixed exploration std (the polish phase)
    before = agent.log_std.detach().clone()
    GroupSteps(adam, network_groups(agent)).step(ACTOR)
    assert torch.equal(agent.log_std, before) and agent.log_std not in adam.state


@pytest.mark.parametrize("settings", [dict(), dict(fused=True, amsgrad=True), dict(fused=True, weight_decay=0.1)])
def test_other_adams_are_refused(settings):
    agent = _agent()
    with pytest.raises(ValueError, match="GroupSteps"):
        GroupSteps(torch.optim.Adam(agent.parameters(), lr=1e-3, **settings), network_groups(agent))
