"""PPO training of the driving policy and its TorchScript export."""
