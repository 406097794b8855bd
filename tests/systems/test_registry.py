"""The system registry: self-registration, discovery, and the errors of a wrong registration."""

from dataclasses import dataclass
from typing import ClassVar

import pytest

from lyapest import systems
from lyapest.systems import LinearMap, Pendulum


def test_every_built_in_module_registers_its_systems():
    assert systems.available() == [
        "cartpole",
        "double_pendulum",
        "fully_actuated_double_pendulum",
        "henon",
        "linear_flow",
        "linear_map",
        "logistic",
        "lorenz",
        "pendulum",
        "rossler",
    ]
    assert type(systems.get("double-pendulum")).__module__ == "lyapest.systems.double_pendulum"
    assert "zoo.chua" not in systems.available()  # the zoo keeps its own namespace


def test_registering_a_class_again_is_harmless():
    assert systems.register(Pendulum) is Pendulum
    assert systems.available().count("pendulum") == 1


def test_a_taken_name_is_refused_with_the_holder():
    @dataclass(frozen=True, eq=False)
    class Impostor(LinearMap):
        name: ClassVar[str] = "pendulum"

    with pytest.raises(ValueError, match=r"already registered by lyapest\.systems\.pendulum"):
        systems.register(Impostor)
    assert type(systems.get("pendulum")) is Pendulum


def test_bad_registrations_name_the_problem():
    with pytest.raises(ValueError, match="expects a System subclass"):
        systems.register(object)
    with pytest.raises(ValueError, match="no system 'nope' is registered"):
        systems.unregister("nope")

    @dataclass(frozen=True, eq=False)
    class Zooish(LinearMap):
        name: ClassVar[str] = "zoo.fake"

    with pytest.raises(ValueError, match="belong to the zoo"):
        systems.register(Zooish)


def test_a_registered_user_system_is_found_and_forgotten():
    @dataclass(frozen=True, eq=False)
    class Scaled(LinearMap):
        name: ClassVar[str] = "test_scaled_map"

    systems.register(Scaled)
    try:
        assert isinstance(systems.get("test-scaled-map"), Scaled)
    finally:
        systems.unregister("test_scaled_map")
    with pytest.raises(ValueError, match="unknown system 'test_scaled_map'"):
        systems.get("test_scaled_map")
