"""Import the package first: it picks MuJoCo's headless GL backend before mujoco is imported."""

import neatnc_mj  # noqa: F401
