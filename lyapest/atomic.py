"""Atomic file output: write beside the target, then ``os.replace`` it into place."""

from __future__ import annotations

import os
import secrets
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path that becomes ``path`` only if the block succeeds.

    The temporary file lives in the target's folder (created if needed) so the
    final :func:`os.replace` is a rename on one file system: a reader sees
    either the old file or the complete new one, never a half-written one. On
    an exception the temporary file is removed and ``path`` is left untouched.

    Parameters
    ----------
    path : str or PathLike
        Final location of the file.

    Yields
    ------
    Path
        Where to write; it keeps the target's suffix (``.png``, ``.npz``) so
        writers that infer a format from the name still do.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # A fresh unlikely name, not mkstemp: mkstemp's file would keep mode 0600
    # after the rename, where a user expects the umask's usual permissions.
    tmp_path = path.with_name(
        f".{path.name}.{os.getpid()}-{secrets.token_hex(4)}.tmp{path.suffix}"
    )
    try:
        yield tmp_path
        os.replace(tmp_path, path)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise
