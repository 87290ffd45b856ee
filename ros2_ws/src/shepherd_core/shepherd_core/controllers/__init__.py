"""Driving controllers: the TorchScript PPO policy and the vortex heuristic."""
