"""``python -m service.cli``: the ``axisph`` command."""

import sys

from service.cli import main

sys.exit(main())
