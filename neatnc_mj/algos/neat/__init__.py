"""NEAT-NC and vanilla NEAT on neat-python, every genome evaluated in physics."""
