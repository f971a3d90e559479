"""``python -m stiffmap``: the ``stiffmap`` command."""

import sys

from stiffmap.cli import main

sys.exit(main())
