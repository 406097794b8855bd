"""Progress reporting shared by the long computations (spectra, landscapes)."""

from __future__ import annotations

from collections.abc import Callable

__all__ = ["progress_bar"]


def progress_bar(
    progress, total: int, unit: str = "state", desc: str = "spectra", **tqdm_options
) -> tuple[Callable[[int], object], Callable[[], object]]:
    """``(update, close)`` for a tqdm bar, a user callable, or nothing.

    Parameters
    ----------
    progress : bool or callable
        ``True``: a tqdm bar; a callable: called with the count of each
        finished piece; ``False``/``None``: silent.
    total : int
        Count the bar runs to.
    unit, desc : str
        The bar's unit and label.
    **tqdm_options
        Passed to :class:`tqdm.auto.tqdm` (e.g. ``unit_scale=True``).
    """
    if callable(progress):
        return progress, lambda: None
    if not progress:
        return (lambda n: None), lambda: None
    from tqdm.auto import tqdm

    bar = tqdm(total=total, unit=unit, desc=desc, **tqdm_options)
    return bar.update, bar.close
