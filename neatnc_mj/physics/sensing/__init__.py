"""What the robot senses: navigation cells, border-cell models, exact occupancy, MuJoCo's rays."""
