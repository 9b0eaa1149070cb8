"""``python -m hpso_cpp``: the ``hpso`` command line."""

import sys

from hpso_cpp.cli import main

sys.exit(main())
