"""Old private name of :mod:`lyapest.validation` (a shim).

Kept only while files refactored on another branch still import it; new code
imports :mod:`lyapest.validation`.
"""

from lyapest.validation import positive_int  # noqa: F401
