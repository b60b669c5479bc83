"""Robots stepped through a maze in MuJoCo: the simulator (``simulator``, a front over its parts:
``movers``, ``stepping``, ``sensing.senses`` and the agents' arrays in ``state``), its compiled
kernels (``kernels``, ``population_kernels``), perturbations (``perturb``) and the sensing
models (``sensing``)."""
