"""What the robot senses: the navigation cells, the border-cell models, exact occupancy,
MuJoCo's rays, and the simulator's sensing pass over them (``senses``)."""
