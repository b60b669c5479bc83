"""What a maze and a robot are: mazes as data, generators and importers, the MuJoCo world, the
robot, the geodesic field."""
