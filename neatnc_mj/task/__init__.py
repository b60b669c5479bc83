"""The navigation task: the fitness terms and the episode that drives policies through a maze."""
