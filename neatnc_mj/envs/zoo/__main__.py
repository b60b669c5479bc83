"""``python -m neatnc_mj.envs.zoo TOOL ...``: rl-zoo3's TOOL with the neatnc-mj ids registered."""

from neatnc_mj.envs.zoo import main

raise SystemExit(main())
