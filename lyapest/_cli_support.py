"""Old private name of :mod:`lyapest.cli_support` (a shim).

Kept only while files refactored on another branch still import it; new code
imports :mod:`lyapest.cli_support`.
"""

from lyapest.cli_support import OneLineParser, UsageError, run_command  # noqa: F401
