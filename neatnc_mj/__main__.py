"""``python -m neatnc_mj``: the ``neatnc`` command."""

import sys

from neatnc_mj.cli import main

sys.exit(main())
