"""What a maze and a robot are: mazes as data, made or imported, the MuJoCo world, the robot."""
