"""``python -m drake_quad.cli``: the ``drake-quad`` command."""

import sys

from drake_quad.cli import main

sys.exit(main())
