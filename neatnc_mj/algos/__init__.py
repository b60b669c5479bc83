"""The algorithms: a registry and one driver per family (NEAT, PPO, classical controllers)."""
