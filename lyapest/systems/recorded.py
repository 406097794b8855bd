"""The coordinates of a recording, as a system without equations (for data-side landscapes).

:class:`RecordedSpace` carries what a :class:`~lyapest.dataset.TrajectoryDataset`
knows about its state space (coordinate names, periods, action names,
``dt``) in the shape of a :class:`~lyapest.systems.System`, so that the one
landscape builder (:func:`lyapest.landscape.compute_landscape`) can lay a grid
over recorded data when no model exists: the spectra then come from a fitted
estimator, never from this object, which refuses to be stepped.
"""

from __future__ import annotations

from dataclasses import dataclass

from lyapest.systems.base import System

__all__ = ["RecordedSpace"]


@dataclass(frozen=True, eq=False)
class RecordedSpace(System):
    """A recording's state space: names, periods and ``dt``, no equations.

    Parameters
    ----------
    label : str
        Its name in landscapes and figures (e.g. the dataset's file name).
    coordinates : tuple of str
        State coordinate names.
    coordinate_periods : tuple of (float or None)
        Period of each coordinate, ``None`` where it is not periodic.
    actions : tuple of str
        Action coordinate names (empty for an autonomous recording).
    dt : float
        Time between samples in s.

    Examples
    --------
    >>> from lyapest import record, systems
    >>> ds = record(systems.get("pendulum", dt=0.1), [[0.1, 0.0]], 20, seed=0)
    >>> space = RecordedSpace.from_dataset(ds, "swing")
    >>> space.state_names, space.periods[1], space.dt
    (('theta', 'theta_dot'), None, 0.1)
    """

    label: str = "data"
    coordinates: tuple[str, ...] = ()
    coordinate_periods: tuple[float | None, ...] = ()
    actions: tuple[str, ...] = ()

    @classmethod
    def from_dataset(cls, dataset, label: str = "data") -> RecordedSpace:
        """The state space of a :class:`~lyapest.dataset.TrajectoryDataset`."""
        return cls(
            label=str(label),
            coordinates=tuple(dataset.state_names),
            coordinate_periods=tuple(dataset.periods),
            actions=tuple(dataset.action_names) if dataset.action_dim else (),
            dt=float(dataset.dt),
        )

    # The class attributes of a System, read from the fields instead.
    @property
    def name(self) -> str:  # type: ignore[override]
        """``label``."""
        return self.label

    @property
    def state_names(self) -> tuple[str, ...]:  # type: ignore[override]
        """``coordinates``."""
        return self.coordinates

    @property
    def action_names(self) -> tuple[str, ...]:  # type: ignore[override]
        """``actions``."""
        return self.actions

    @property
    def state_periods(self) -> tuple[float | None, ...]:  # type: ignore[override]
        """``coordinate_periods`` (none periodic when empty)."""
        return self.coordinate_periods or (None,) * len(self.coordinates)

    def vector_field(self, x, u):
        """Refused: a recording has no equations."""
        raise ValueError(
            f"{self.label!r} is a recording's state space, with no equations to step: its "
            "spectra come from a fitted estimator (data_landscape(..., spectra=...))"
        )

    def jacobian(self, x, u):
        """Refused: a recording has no equations."""
        return self.vector_field(x, u)
