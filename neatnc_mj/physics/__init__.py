"""Robots stepped through a maze in MuJoCo: the simulator, its kernels, perturbations, sensing."""
