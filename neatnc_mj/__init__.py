"""NEAT-NC in MuJoCo: navigation-cell neuroevolution for a differential-drive robot."""

__version__ = "0.1.0"
