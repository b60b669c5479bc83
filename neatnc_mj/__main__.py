"""``python -m neatnc_mj``: the ``neatnc`` command."""

import sys

from neatnc_mj.cli.main import main

sys.exit(main())
