"""Old private name of :mod:`lyapest.atomic` (a shim).

Kept only while files refactored on another branch still import it; new code
imports :mod:`lyapest.atomic`.
"""

from lyapest.atomic import atomic_path  # noqa: F401
