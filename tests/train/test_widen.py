"""Adam's state for a network widened to new inputs (a fork with ``+history=rays`` or
``+teacher=privileged``): the old weights take exactly the step the unwidened optimiser would
have taken, the new ones start from rest."""

from __future__ import annotations

import torch
from torch import nn

from sparsevis.training.widen import widened_optimizer_state


def _trained(net: nn.Module, steps: int = 3) -> torch.optim.Adam:
    optim = torch.optim.Adam(net.parameters(), lr=1e-2)
    gen = torch.Generator().manual_seed(0)
    for _ in range(steps):
        optim.zero_grad()
        net(torch.randn(8, net[0].in_features, generator=gen)).pow(2).sum().backward()
        optim.step()
    return optim


def _widen(net: nn.Sequential, extra: int) -> nn.Sequential:
    wide = nn.Sequential(nn.Linear(net[0].in_features + extra, net[0].out_features), nn.Tanh(), nn.Linear(4, 1))
    state = net.state_dict()
    first = torch.zeros_like(wide[0].weight)
    first[:, : net[0].in_features] = state["0.weight"]
    wide.load_state_dict({**state, "0.weight": first})
    return wide


def test_the_old_weights_step_as_before_and_the_new_ones_start_from_rest():
    torch.manual_seed(0)
    net = nn.Sequential(nn.Linear(3, 4), nn.Tanh(), nn.Linear(4, 1))
    optim = _trained(net)
    wide = _widen(net, extra=2)
    wide_optim = torch.optim.Adam(wide.parameters(), lr=1e-2)
    state = widened_optimizer_state(optim.state_dict(), wide_optim)
    assert state is not None
    wide_optim.load_state_dict(state)
    moments = wide_optim.state[wide[0].weight]
    assert torch.equal(moments["exp_avg"][:, 3:], torch.zeros(4, 2)) and moments["exp_avg_sq"][:, :3].gt(0).all()
    x = torch.randn(8, 3)
    for model, opt, inputs in ((net, optim, x), (wide, wide_optim, torch.cat([x, torch.zeros(8, 2)], 1))):
        opt.zero_grad()
        model(inputs).pow(2).sum().backward()
        opt.step()
    assert torch.allclose(wide[0].weight[:, :3], net[0].weight, atol=1e-7)  # the same step
    assert torch.equal(wide[0].weight[:, 3:], torch.zeros(4, 2))  # no gradient from zero inputs, at rest
    assert torch.allclose(wide[2].weight, net[2].weight, atol=1e-7)


def test_networks_that_differ_otherwise_give_none():
    net = nn.Sequential(nn.Linear(3, 4), nn.Tanh(), nn.Linear(4, 1))
    optim = _trained(net)
    other = nn.Sequential(nn.Linear(3, 5), nn.Tanh(), nn.Linear(5, 1))  # more units, not more inputs
    assert widened_optimizer_state(optim.state_dict(), torch.optim.Adam(other.parameters())) is None
    fewer = nn.Sequential(nn.Linear(3, 1))
    assert widened_optimizer_state(optim.state_dict(), torch.optim.Adam(fewer.parameters())) is None
