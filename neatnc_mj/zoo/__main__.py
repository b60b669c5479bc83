"""``python -m neatnc_mj.zoo TOOL ...``: rl-zoo3's TOOL with the neatnc-mj ids registered."""

from neatnc_mj.zoo import main

raise SystemExit(main())
