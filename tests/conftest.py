"""Import the package first: it picks MuJoCo's headless GL backend before mujoco is imported.
The tests sign and check resume files with a key of their own, never the user's."""

import os
import tempfile

import neatnc_mj  # noqa: F401

os.environ["NEATNC_CONFIG_DIR"] = tempfile.mkdtemp(prefix="neatnc-test-config-")
