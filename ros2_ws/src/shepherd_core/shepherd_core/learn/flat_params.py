"""The trainer's parameters and gradients as views of one buffer each, so that the per-minibatch optimizer
work is a few calls on one tensor instead of a few calls per layer.

torch's (unfused) Adam is elementwise and the gradient clip multiplies every gradient by one factor, so
both give the same bits on the buffer as on the layers one by one; the clip's norm is computed per layer
and then over the layers, exactly as :func:`torch.nn.utils.clip_grad_norm_` does. torch's fused Adam
rounds by tensor layout, so the trainer runs it on the layers (views into the buffer).
"""

from __future__ import annotations

from typing import Any, Sequence

import torch
from torch import nn


class FlatParameters:
    """The trainable parameters of ``groups`` (lists of parameters, each clipped on its own) made views of
    one float32 buffer (:attr:`param`), their gradients views of another (:attr:`param`'s grad).

    Backward accumulates into the gradient views in place, so the buffer always holds every gradient;
    :meth:`check` says whether that still holds. Parameters that do not require gradients are left alone.
    """

    def __init__(self, groups: Sequence[Sequence[nn.Parameter]]) -> None:
        groups = [[p for p in g if p.requires_grad] for g in groups]
        members = [p for g in groups for p in g]
        self.param = nn.Parameter(torch.cat([p.detach().reshape(-1) for p in members]))
        self.param.grad = torch.zeros_like(self.param)
        self.members = members
        self.segments: list[tuple[int, int, list[torch.Tensor]]] = []
        offset = 0
        for group in groups:
            start = offset
            for p in group:
                n = p.numel()
                p.data = self.param.data[offset : offset + n].view_as(p)
                p.grad = self.param.grad[offset : offset + n].view_as(p)
                offset += n
            self.segments.append((start, offset, [p.grad for p in group]))

    def zero_grad(self, group: int | None = None) -> None:
        """Every gradient (or group ``group``'s) to 0 (backward then adds into the buffer)."""
        if group is None:
            self.param.grad.zero_()
        else:
            start, end, _ = self.segments[group]
            self.param.grad[start:end].zero_()

    def check(self) -> None:
        """Raise if a parameter or its gradient no longer lies in the buffers (something replaced it)."""
        for p in self.members:
            if p.grad is None or p.grad.untyped_storage().data_ptr() != self.param.grad.untyped_storage().data_ptr():
                raise RuntimeError("a gradient left the flat buffer (replaced instead of accumulated)")
            if p.untyped_storage().data_ptr() != self.param.untyped_storage().data_ptr():
                raise RuntimeError("a parameter left the flat buffer")

    def clip(self, max_norm: float, group: int | None = None) -> None:
        """:func:`torch.nn.utils.clip_grad_norm_` of each group (or of group ``group`` only), in place: the same
        norms and factor, one multiplication per group."""
        grad = self.param.grad
        for start, end, grads in self.segments if group is None else self.segments[group : group + 1]:
            if start == end:
                continue
            norms = torch._foreach_norm(grads, 2.0)
            total = torch.linalg.vector_norm(torch.stack(norms), 2.0)
            grad[start:end].mul_(torch.clamp(float(max_norm) / (total + 1e-6), max=1.0))

    def adam_state(self, saved: dict[str, Any], layers: Sequence[nn.Parameter]) -> dict[str, Any]:
        """The state dict for an Adam over :attr:`param` of a saved one: itself, or, saved by an Adam over
        the ``layers`` one by one (``agent.parameters()``, a checkpoint of a trainer before the flat
        buffer), their moments concatenated in this buffer's order."""
        keys = saved["param_groups"][0]["params"]
        if len(keys) == 1:
            return saved
        if len(keys) != len(layers):
            raise ValueError(f"the saved optimizer holds {len(keys)} parameters, the networks {len(layers)}")
        key_of = {id(p): k for p, k in zip(layers, keys)}
        state = [saved["state"].get(key_of[id(p)]) for p in self.members]  # none: never had a gradient
        steps = {float(s["step"]) for s in state if s is not None}
        if len(steps) > 1:
            raise ValueError(f"the saved optimizer's layers took different numbers of steps ({sorted(steps)})")
        group = {k: v for k, v in saved["param_groups"][0].items() if k != "params"}
        if not steps:
            return {"state": {}, "param_groups": [{**group, "params": [0]}]}
        step = torch.as_tensor(next(s["step"] for s in state if s is not None)).clone()
        pairs = list(zip(self.members, state))
        moments = {
            name: torch.cat([(torch.zeros_like(p) if s is None else s[name]).reshape(-1) for p, s in pairs])
            for name in ("exp_avg", "exp_avg_sq")
        }
        return {"state": {0: {"step": step, **moments}}, "param_groups": [{**group, "params": [0]}]}
