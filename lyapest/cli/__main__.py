"""``python -m lyapest.cli``: the ``lyapest`` command line."""

import sys

from lyapest.cli import main

sys.exit(main())
