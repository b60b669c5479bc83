"""rl-zoo3's ``record_video`` for the neatnc-mj ids: it has no ``--gym-packages``, so this
imports ``neatnc_mj`` (registering the ids) and runs it with the same arguments:

    python docs/rl/zoo_record_video.py --algo ppo --env NeatNC/SMaze-v0 -f logs -n 300 \
        --env-kwargs observation:"'cells'"
"""

import runpy

import neatnc_mj  # noqa: F401  (registers NeatNC/SMaze-v0, NeatNC/Dynamic-v0, NeatNC/Zigzag-v0)

runpy.run_module("rl_zoo3.record_video", run_name="__main__")
