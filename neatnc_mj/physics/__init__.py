"""Robots stepped through a maze in MuJoCo: the simulator, its compiled kernels, perturbations and
the sensing models."""
