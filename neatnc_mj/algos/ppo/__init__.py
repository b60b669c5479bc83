"""The deep-RL baseline: Stable-Baselines3 PPO on the maze envs."""
