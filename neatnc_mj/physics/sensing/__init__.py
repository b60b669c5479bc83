"""What the robot senses: the navigation cells, the border-cell models, exact occupancy and
MuJoCo's rays."""
