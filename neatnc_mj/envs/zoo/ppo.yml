# rl-zoo3 hyperparameters for the neatnc-mj ids: the paper's PPO settings, 8 envs a rollout.
# `python -m neatnc_mj.envs.zoo train --algo ppo ...` uses this file unless given --conf-file;
# `python -m neatnc_mj.envs.zoo hyperparams` prints its path, for rl_zoo3's own --conf-file.
NeatNC/SMaze-v0: &paper
  n_envs: 8
  n_timesteps: !!float 5e5
  policy: 'MlpPolicy'
  n_steps: 512
  batch_size: 128
  gamma: 1.0
  gae_lambda: 1.0
  learning_rate: !!float 3e-4
  policy_kwargs: "dict(net_arch=[128, 128])"
NeatNC/Dynamic-v0: *paper
NeatNC/Zigzag-v0: *paper
