"""Fused Adam steps of one network at a time, for a trainer whose actor and critic step in two threads.

:class:`GroupSteps` takes a ``torch.optim.Adam(..., fused=True)`` over the agent's layers and steps the
layers of one group (the actor with its log-std, or the critic) through torch's fused Adam kernel, the
kernel ``optimizer.step()`` runs. The kernel treats each tensor on its own, so stepping the groups one
after the other gives the bits of one ``optimizer.step()`` over all layers; the state stays in the
optimizer (its ``state_dict`` and ``load_state_dict`` are unchanged). It also skips the optimizer's per-call
Python work, which lies on the update's critical path (``experiments/speed/README.md``).
"""

from __future__ import annotations

from typing import Sequence

import torch
from torch import nn


class GroupSteps:
    """Steps of ``optimizer`` (a fused, single-group Adam without weight decay or amsgrad) on one of
    ``groups`` (lists of its parameters) at a time: :meth:`step` ``(g)``."""

    def __init__(self, optimizer: torch.optim.Adam, groups: Sequence[Sequence[nn.Parameter]]) -> None:
        group = optimizer.param_groups
        settings = group[0] if len(group) == 1 else {}
        if not (settings.get("fused") and not settings["amsgrad"] and settings["weight_decay"] == 0.0):
            raise ValueError("GroupSteps needs one fused Adam parameter group without amsgrad or weight decay")
        if settings["maximize"] or settings.get("decoupled_weight_decay"):
            raise ValueError("GroupSteps needs a plain (minimising) Adam")
        mine = {id(p) for p in settings["params"]}
        if any(id(p) not in mine for g in groups for p in g):
            raise ValueError("a group holds a parameter the optimizer does not")
        self.optimizer = optimizer
        self.groups = [list(g) for g in groups]

    def _state(self, p: nn.Parameter) -> dict:
        """The optimizer's state of ``p``, made as torch's fused Adam makes it on its first step."""
        state = self.optimizer.state[p]
        if len(state) == 0:
            state["step"] = torch.zeros((), dtype=torch.float32, device=p.device)
            state["exp_avg"] = torch.zeros_like(p, memory_format=torch.preserve_format)
            state["exp_avg_sq"] = torch.zeros_like(p, memory_format=torch.preserve_format)
        return state

    def step(self, g: int) -> None:
        """One Adam step of group ``g``'s parameters that have a gradient, at the optimizer's current lr."""
        params = [p for p in self.groups[g] if p.grad is not None]
        if not params:
            return
        states = [self._state(p) for p in params]
        settings = self.optimizer.param_groups[0]
        beta1, beta2 = settings["betas"]
        steps = [s["step"] for s in states]
        with torch.no_grad():
            torch._foreach_add_(steps, 1)
            torch._fused_adam_(
                params,
                [p.grad for p in params],
                [s["exp_avg"] for s in states],
                [s["exp_avg_sq"] for s in states],
                [],
                steps,
                amsgrad=False,
                lr=settings["lr"],
                beta1=beta1,
                beta2=beta2,
                weight_decay=0.0,
                eps=settings["eps"],
                maximize=False,
                grad_scale=None,
                found_inf=None,
            )
