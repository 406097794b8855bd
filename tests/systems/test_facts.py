"""Facts on the systems: consistent with their coordinates, physically sensible, immutable."""

from dataclasses import FrozenInstanceError, dataclass
from typing import ClassVar

import numpy as np
import pytest

from lyapest import model_spectrum, systems
from lyapest.systems import SystemFacts

ROBOTS = ("pendulum", "cartpole", "double_pendulum", "fully_actuated_double_pendulum")
ALL = tuple(systems.available())


@pytest.mark.parametrize("name", ALL)
def test_facts_name_only_the_systems_own_coordinates(name):
    system = systems.get(name)
    facts = system.facts
    names = set(system.state_names)
    assert set(facts.units) <= names
    assert set(facts.ranges) <= names
    assert set(facts.invariant_coordinates) <= names
    for a, b in facts.planes or ():
        assert {a, b} <= names and a != b


@pytest.mark.parametrize("name", ALL)
def test_ranges_cover_exactly_the_non_periodic_coordinates(name):
    # Periodic coordinates span one period, so a range for one would be ignored;
    # every other coordinate needs one for a default landscape.
    system = systems.get(name)
    if name.startswith("linear_"):  # a user matrix: no natural range
        assert system.facts.ranges == {}
        return
    non_periodic = {
        n for n, p in zip(system.state_names, system.periods, strict=True) if p is None
    }
    assert set(system.facts.ranges) == non_periodic
    for lo, hi in system.facts.ranges.values():
        assert lo < hi


@pytest.mark.parametrize("name", ROBOTS)
def test_robots_carry_an_upright_state_an_energy_and_a_task(name):
    system = systems.get(name)
    assert system.upright is not None and system.has_energy
    assert system.facts.action_limit > 0 and system.facts.control_dt == pytest.approx(0.1)
    assert system.facts.horizon_seconds > 0
    assert system.facts.spearman_target is not None
    assert system.facts.upright_tolerance is not None
    # Angles from hanging down: rest has zero energy, upright is the energy to reach.
    assert system.energy(np.zeros(system.state_dim)) == pytest.approx(0.0, abs=1e-12)
    assert np.all(system.energy(system.upright) > 0)
    np.testing.assert_array_equal(system.reference_state, system.upright)
    # Angles carry radians, their rates rad/s.
    for coordinate, period in zip(system.state_names, system.periods, strict=True):
        if period is not None:
            assert system.facts.unit(coordinate) == "rad"
            assert system.facts.unit(coordinate + "_dot") == "rad/s"


@pytest.mark.parametrize("name", ROBOTS)
def test_velocity_ranges_reach_the_upright_energy(name):
    # Each velocity range, alone and starting from rest, carries at least the
    # upright state's energy, so that a default landscape spans the swing-up.
    system = systems.get(name)
    e_up = float(np.squeeze(system.energy(system.upright)))
    for coordinate, (lo, hi) in system.facts.ranges.items():
        if not coordinate.endswith("_dot") or coordinate == "x_dot":
            continue
        state = np.zeros(system.state_dim)
        state[system.state_names.index(coordinate)] = max(abs(lo), abs(hi))
        assert float(np.squeeze(system.energy(state))) >= e_up, coordinate


def test_pendulum_range_covers_the_separatrix():
    p = systems.get("pendulum")
    separatrix = 2 * np.sqrt(p.gravity / p.length)  # speed at the bottom on the separatrix
    lo, hi = p.facts.ranges["theta_dot"]
    assert lo < -separatrix and hi > separatrix


def test_cartpole_spectrum_does_not_depend_on_its_invariant_coordinates():
    s = systems.get("cartpole", dt=0.02)
    rng = np.random.default_rng(0)
    base = rng.uniform(-1, 1, (20, 4)) * [0, 0, np.pi, 3]
    shifted = base.copy()
    for c in s.facts.invariant_coordinates:
        shifted[:, s.state_names.index(c)] = rng.uniform(-2, 2, 20)
    np.testing.assert_allclose(
        model_spectrum(s, shifted, 20), model_spectrum(s, base, 20), rtol=1e-9, atol=1e-9
    )


@pytest.mark.parametrize("name", ["lorenz", "rossler", "henon", "logistic"])
def test_chaotic_reference_is_the_typical_state_and_has_no_energy(name):
    s = systems.get(name)
    assert s.upright is None and not s.has_energy
    np.testing.assert_array_equal(s.reference_state, s.typical_state)
    with pytest.raises(NotImplementedError, match="energy"):
        s.energy(s.typical_state)


def test_reference_state_falls_back_to_zeros_and_title_to_the_name():
    @dataclass(frozen=True, eq=False)
    class Decay(systems.FlowSystem):
        name: ClassVar[str] = "decay"
        state_names: ClassVar[tuple[str, ...]] = ("x", "y")

        def vector_field(self, x, u):
            return -x

        def jacobian(self, x, u):
            return np.broadcast_to(-np.eye(2), (x.shape[0], 2, 2))

    d = Decay()
    assert d.title == "decay" and d.facts == SystemFacts()
    assert d.upright is None and d.typical_state is None and not d.has_energy
    np.testing.assert_array_equal(d.reference_state, [0.0, 0.0])
    assert d.facts.unit("x") == ""


def test_titles_of_the_builtin_systems():
    assert systems.get("double_pendulum").title == "Double pendulum"
    assert systems.get("cartpole").title == "Cart-pole"
    assert systems.get("lorenz").title == "Lorenz"


def test_facts_are_read_only():
    facts = systems.get("pendulum").facts
    with pytest.raises(FrozenInstanceError):
        facts.horizon_seconds = 1.0
    with pytest.raises(TypeError):
        facts.ranges["theta_dot"] = (-1.0, 1.0)
    # The dict a caller passed is copied, not kept.
    ranges = {"x": (0.0, 1.0)}
    f = SystemFacts(ranges=ranges)
    ranges["x"] = (5.0, 6.0)
    assert f.ranges["x"] == (0.0, 1.0)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"ranges": {"x": (1.0, 0.0)}}, r"ranges\['x'\]=\(1.0, 0.0\) must be finite with lo < hi"),
        ({"horizon_seconds": 0.0}, "horizon_seconds=0.0 must be a finite positive"),
        ({"control_dt": float("nan")}, "control_dt=nan"),
        ({"report_grid": 1}, "report_grid=1 must be a whole number >= 2"),
    ],
)
def test_bad_facts_name_the_field(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SystemFacts(**kwargs)
