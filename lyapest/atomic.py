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
    check_writable(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # A fresh unlikely name, not mkstemp: mkstemp's file would keep mode 0600
    # after the rename, where a user expects the umask's usual permissions.
    tmp_path = path.with_name(
        f".{path.name}.{os.getpid()}-{secrets.token_hex(4)}.tmp{path.suffix}"
    )
    try:
        yield tmp_path
        os.replace(tmp_path, path)
    except OSError as exc:
        tmp_path.unlink(missing_ok=True)
        # The user named ``path``; the temporary name would only confuse.
        raise OSError(f"cannot write {path}: {exc.strerror or exc}") from None
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise


def check_writable(path: str | os.PathLike, *, folder: bool = False) -> Path:
    """Raise a clear ``ValueError`` now if ``path`` cannot be written later.

    Meant for the start of a long command, so that a bad output path fails
    before the work rather than after it. Missing parent folders are fine
    (they are created when writing); a parent that is a file, a target that is
    a folder (or a file, for ``folder=True``) and a place this process cannot
    create files in are refused.

    Parameters
    ----------
    path : str or PathLike
        An output file, or with ``folder=True`` an output folder.
    folder : bool, default=False

    Returns
    -------
    Path
    """
    path = Path(path)
    if folder and path.exists() and not path.is_dir():
        raise ValueError(f"cannot write into {path}: it is a file, not a folder")
    if not folder and path.is_dir():
        raise ValueError(f"cannot write {path}: it is a folder; give a file name")
    ancestor = path if folder else path.parent
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise ValueError(f"cannot write {path}: {ancestor} is a file, not a folder")
    # Create and remove a probe: os.access says yes to root on read-only and
    # virtual file systems (/proc), where creating a file still fails.
    probe = ancestor / f".{path.name}.{os.getpid()}-{secrets.token_hex(4)}.probe"
    try:
        probe.touch()
        probe.unlink()
    except OSError as exc:
        raise ValueError(
            f"cannot write {path}: no file can be created in {ancestor} ({exc.strerror})"
        ) from None
    return path
