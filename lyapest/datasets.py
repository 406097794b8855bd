"""Built-in recorded datasets of the three robots, their recipes, and other formats.

The repository's ``datasets/`` folder holds, for each of the pendulum, the
cart-pole and the double pendulum, two recordings made the way a robot (or
an RL agent before it has learnt anything) could make them:

``<system>-rest``
    Episodes that start at rest (the environments' reset: all zeros plus
    uniform noise of ±0.05 on every coordinate), driven by exploratory
    actions. No auxiliary exploration: nothing ever puts the system in an
    arbitrary state.
``<system>-random``
    The contrast: the same actions, but episodes start uniformly over the
    state box of the system's default landscape ranges (``facts.ranges``)
    with the angles anywhere (the environments' ``random_reset=True``).

The double pendulum with a torque at both joints
(``fully_actuated_double_pendulum``) has the same two recordings.

Every recording uses the RL task's control step and actuator limit, which
live with each system (``facts.control_dt``, 0.1 s with the action held over
the step, and ``facts.action_limit``), 10 RK4 substeps (:data:`SUBSTEPS`) and
episodes of 200 steps (20 s, :data:`EPISODE_STEPS`). The RL tasks
(``rl.tasks``) read these same numbers, so that the library never imports
``rl`` (and through it torch) and the two cannot drift apart.

:func:`load_builtin` reads one of them and checks it against the checksums in
:data:`BUILTIN`; :func:`record_exploration` is the recorder; the script
``datasets/make_datasets.py`` regenerates the files from :data:`BUILTIN`'s
recipes. :func:`lyapest.minari.from_minari` (also importable from here) reads a
local Minari (offline-RL) dataset.

Examples
--------
>>> from lyapest.datasets import load_builtin
>>> ds = load_builtin("pendulum-rest")  # doctest: +SKIP
>>> ds.n_episodes, ds.dt  # doctest: +SKIP
(200, 0.1)
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import zipfile
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from lyapest import systems as _systems
from lyapest.atomic import atomic_path
from lyapest.dataset import FORMAT_VERSION, TrajectoryDataset
from lyapest.minari import from_minari  # noqa: F401  (its home before lyapest.minari)
from lyapest.recording import record_exploration
from lyapest.systems.base import System

__all__ = [
    "SUBSTEPS",
    "EPISODE_STEPS",
    "REST_NOISE",
    "CART_CENTRING",
    "Recipe",
    "BuiltinDataset",
    "BUILTIN",
    "builtin_names",
    "find_builtin",
    "resolve_dataset",
    "builtin_root",
    "builtin_path",
    "load_builtin",
    "record_exploration",
    "save_compact",
    "content_digest",
    "file_digest",
    "from_minari",
]

#: RK4 substeps per control step of the recordings and of the RL tasks
#: (``rl.tasks.Task.substeps``).
SUBSTEPS = 10
#: Steps per episode, 20 s (``rl.tasks.Task.episode_steps``).
EPISODE_STEPS = 200
#: Half-width of the uniform noise around rest at reset (``rl.tasks.Task.rest_noise``).
REST_NOISE = 0.05
#: Gains ``(k_x, k_v)`` in N/m and N·s/m of the cart-centring term of the
#: cart-pole recordings. The dynamics ignore the cart's position, so without
#: it the cart would drift tens of metres in an episode; this weak feedback
#: keeps 98% of the rest-start samples within ±1.9 m of the origin (the RL
#: track is ±2.4 m) while leaving most of the 2 N to exploration.
CART_CENTRING = (2.0, 2.0)

_STARTS = ("rest", "random", "box")


@dataclass(frozen=True)
class Recipe:
    """How one built-in dataset is recorded.

    Parameters
    ----------
    system : str
        Registered name of the system.
    start : {"rest", "random", "box"}
        Episodes start at rest plus uniform noise of ``REST_NOISE``,
        uniformly over the landscape box (angles anywhere), or uniformly in
        ``box`` (angles wrapped).
    n_episodes : int
    seed : int
        Seeds both the start states and the action noise.
    n_steps : int, default=EPISODE_STEPS
        Steps per episode (each episode has ``n_steps + 1`` samples).
    correlation_time : float, default=1.0
        Correlation time of the Ornstein–Uhlenbeck actions in s.
    feedback : tuple of tuple of float, optional
        Gains ``K`` of shape (m, n): the applied action is
        ``clip(u_OU - K s, -limit, limit)``.
    substeps : int, default=SUBSTEPS
    integrator : {"rk4", "euler"}, default="rk4"
    action_limit : float, optional
        Default the system's ``facts.action_limit``.
    box : ((float, ...), (float, ...)), optional
        ``(centre, half_width)`` of the starts for ``start="box"``.
    state_limits : tuple of float, optional
        ``|s_i|`` clipped to these after every step (``inf``: free), as a
        task that clips its rates or clamps its cart does.

    The RL task profiles (``rl.tasks``) whose datasets these are hold the
    same numbers; ``tests/rl/test_profiles.py`` checks that they agree.
    """

    system: str
    start: str
    n_episodes: int
    seed: int
    n_steps: int = EPISODE_STEPS
    correlation_time: float = 1.0
    feedback: tuple[tuple[float, ...], ...] | None = None
    substeps: int = SUBSTEPS
    integrator: str = "rk4"
    action_limit: float | None = None
    box: tuple[tuple[float, ...], tuple[float, ...]] | None = None
    state_limits: tuple[float, ...] | None = None

    @property
    def facts(self) -> _systems.SystemFacts:
        """The system's facts: its RL task's actuator limit and control step."""
        return _systems.get(self.system).facts

    @property
    def max_action(self) -> float:
        """Actuator limit: ``action_limit``, else the system's ``facts.action_limit``."""
        return self.facts.action_limit if self.action_limit is None else self.action_limit

    @property
    def dt(self) -> float:
        """Control step of the system's RL task in s (``facts.control_dt``)."""
        return self.facts.control_dt

    def make_system(self) -> System:
        """The system at the RL control step (0.1 s, 10 RK4 substeps unless the recipe says)."""
        if self.integrator == "rk4":  # the keyword only where it is not the default
            return _systems.get(self.system, dt=self.dt, substeps=self.substeps)
        return _systems.get(
            self.system, dt=self.dt, substeps=self.substeps, integrator=self.integrator
        )

    def starts(self, rng: np.random.Generator) -> np.ndarray:
        """Start states of the episodes, shape (n_episodes, n)."""
        system = self.make_system()
        n = system.state_dim
        if self.start == "rest":
            return rng.uniform(-REST_NOISE, REST_NOISE, size=(self.n_episodes, n))
        if self.start == "box":
            centre, half = (np.asarray(v, dtype=float) for v in self.box)
            return system.wrap(rng.uniform(centre - half, centre + half, (self.n_episodes, n)))
        if self.start != "random":
            raise ValueError(f"start={self.start!r} must be one of {_STARTS}")
        box = [
            (-np.pi, np.pi) if p is not None else system.facts.ranges[name]
            for name, p in zip(system.state_names, system.periods, strict=True)
        ]
        lo, hi = np.array(box, dtype=float).T
        return rng.uniform(lo, hi, size=(self.n_episodes, n))

    def record(self) -> TrajectoryDataset:
        """Record the dataset (deterministic for a given seed and platform)."""
        start_seed, action_seed = np.random.SeedSequence(self.seed).spawn(2)
        return record_exploration(
            self.make_system(),
            self.starts(np.random.default_rng(start_seed)),
            self.n_steps,
            max_action=self.max_action,
            correlation_time=self.correlation_time,
            feedback=self.feedback,
            seed=np.random.default_rng(action_seed),
            state_limits=self.state_limits,
        )

    def describe(self) -> str:
        """One line for humans: what the recipe records."""
        start = {
            "rest": f"from rest (±{REST_NOISE} noise)",
            "random": "from uniform random states",
            "box": f"uniform in {self.box[0]} ± {self.box[1]}" if self.box else "",
        }[self.start]
        if self.state_limits is not None:
            start += f", |state| clipped to {self.state_limits} each step"
        if (self.substeps, self.integrator) != (SUBSTEPS, "rk4"):
            start += f", {self.substeps} {self.integrator} step(s) per control step"
        fb = "" if self.feedback is None else f", cart centring K={list(self.feedback[0])}"
        return (
            f"{self.n_episodes} episodes × {self.n_steps} steps of {self.dt} s {start}; "
            f"OU actions (std = limit, τ = {self.correlation_time:g} s) clipped to "
            f"±{self.max_action:g}{fb}; seed {self.seed}"
        )


@dataclass(frozen=True)
class BuiltinDataset:
    """A dataset file of ``datasets/`` with its recipe and checksums.

    Attributes
    ----------
    name : str
        ``<system>-<start>``.
    recipe : Recipe
    sha256 : str
        Of the file's bytes (catches corruption and truncation).
    content_sha256 : str
        Of the decoded arrays (:func:`content_digest`): the same for a file
        recompressed by another zlib, different for a dataset recorded
        differently.
    n_samples : int
    """

    name: str
    recipe: Recipe
    sha256: str
    content_sha256: str
    n_samples: int

    @property
    def filename(self) -> str:
        """File name inside ``datasets/``."""
        return f"{self.name}.npz"


def _cart_feedback() -> tuple[tuple[float, ...], ...]:
    k_x, k_v = CART_CENTRING
    return ((k_x, k_v, 0.0, 0.0),)


_INF = float("inf")
_PI = float(np.pi)
#: The authors' tasks as recipe keywords: one step per control step, their
#: actuator limits, their resets (``box``) and per-step clipping.
_PAPER = {
    "pendulum": {
        "substeps": 1,
        "action_limit": 1.25,
        "box": ((0.0, 0.0), (_PI / 64, 8.0)),
        "state_limits": (_INF, 8.0),
    },
    "cartpole": {
        "substeps": 1,
        "action_limit": 2.0,
        "box": ((0.0, 0.0, 0.0, 0.0), (2.0, 1.0, _PI / 2, 8.0)),
        "state_limits": (2.0, _INF, _INF, 8.0),
    },
    "double_pendulum": {
        "substeps": 1,
        "integrator": "euler",
        "action_limit": 7.0,
        "box": ((0.0, 0.0, _PI, 0.0), (_PI / 64, 4.0, _PI / 64, 4.0)),
        "state_limits": (_INF, 4.0, _INF, 1.0),
    },
}
#: Their random resets: every angle anywhere, the other half-widths as their reset's.
_PAPER_RANDOM_HALF = {
    "pendulum": (_PI, 8.0),
    "cartpole": (2.0, 1.0, _PI, 8.0),
    "double_pendulum": (_PI, 4.0, _PI, 4.0),
}


def _paper(task: str, random: bool = False) -> dict:
    out = dict(_PAPER[task])
    if random:
        out["box"] = (tuple(0.0 for _ in _PAPER_RANDOM_HALF[task]), _PAPER_RANDOM_HALF[task])
    return out


# Sizes: the double pendulum needs the most data (a 4-D chaotic flow; the
# prototype reached Spearman 0.93 with 160k transitions, 0.83-0.86 with 40k),
# the pendulum the least. 90% of the episodes train, 10% are held out.
_RECIPES = {
    "pendulum-rest": Recipe("pendulum", "rest", 200, seed=101),
    "pendulum-random": Recipe("pendulum", "random", 200, seed=102),
    "cartpole-rest": Recipe("cartpole", "rest", 500, seed=201, feedback=_cart_feedback()),
    "cartpole-random": Recipe("cartpole", "random", 500, seed=202, feedback=_cart_feedback()),
    "double_pendulum-rest": Recipe("double_pendulum", "rest", 900, seed=301),
    "double_pendulum-random": Recipe("double_pendulum", "random", 900, seed=302),
    # The same double pendulum with a torque at the shoulder too: the same size.
    "fully_actuated_double_pendulum-rest": Recipe(
        "fully_actuated_double_pendulum", "rest", 900, seed=401
    ),
    "fully_actuated_double_pendulum-random": Recipe(
        "fully_actuated_double_pendulum", "random", 900, seed=402
    ),
    # The authors' tasks (rl.tasks' "paper" profiles): their steps, limits,
    # clipping, resets ("-paper") and random resets ("-paper-random").
    "pendulum-paper": Recipe("pendulum", "box", 200, seed=111, **_PAPER["pendulum"]),
    "pendulum-paper-random": Recipe(
        "pendulum", "box", 200, seed=112, **_paper("pendulum", random=True)
    ),
    "cartpole-paper": Recipe(
        "cartpole_paper", "box", 500, seed=211, feedback=_cart_feedback(), **_PAPER["cartpole"]
    ),
    "cartpole-paper-random": Recipe(
        "cartpole_paper",
        "box",
        500,
        seed=212,
        feedback=_cart_feedback(),
        **_paper("cartpole", random=True),
    ),
    "double_pendulum-paper": Recipe(
        "double_pendulum", "box", 900, seed=311, **_PAPER["double_pendulum"]
    ),
    "double_pendulum-paper-random": Recipe(
        "double_pendulum", "box", 900, seed=312, **_paper("double_pendulum", random=True)
    ),
}

# Checksums of the committed files, written by `python datasets/make_datasets.py`
# (it prints them; they are pasted here by hand so that regenerating a file can
# never silently change what counts as the recorded dataset).
_CHECKSUMS: dict[str, tuple[str, str]] = {
    "pendulum-rest": (
        "0abe75ac1a45743a8d8cee956de622032ac54a020dd3a7485bf8c1cf5987e9e1",
        "ea9450ae6024956041f3bbf269ca0b742e31e16f0f44ac08a826a8c985712dba",
    ),
    "pendulum-random": (
        "b9514af960ce50952b752449d2cfc5edbcd1538c2bc07933fb7858713490985c",
        "347c86242e37068bbeb8480dfc27cd4eafb2809bff89c7e3608eb67088d36f89",
    ),
    "cartpole-rest": (
        "98d501d5b94a885c9bc5744a022fe0b8b5e2b3af0340670578bbef58b4bb87c9",
        "a45467c14a5941fafcd97de5fce71fcd0ecfa51c956784243f2d7aefaa4cef3b",
    ),
    "cartpole-random": (
        "abe68bb57f9c6a09f08a2aa6635b9b011f06608179f4ae0a7c654838fbe2a3f4",
        "fd1cdf7ec83e00c7c725b92af43c7b9e99b2cc8ae18a78c70e850e3747852a6d",
    ),
    "double_pendulum-rest": (
        "62bdc761262077662101d5451e146bcf7aed688938a89952c3a701e536c64c59",
        "7f826d74961aa9bee48b8aa2c88074ae871e29ff3a296cb4e5af59644706f801",
    ),
    "double_pendulum-random": (
        "61ea7f094e00ec0ff7bd30661ae1b5c0cc133c5a80facc5c437c02459d6c1058",
        "1f4c3937a449da282a20f0c257adab863eb04705d4136fcfc26b3b3c4cd001df",
    ),
    "fully_actuated_double_pendulum-rest": (
        "511d15d1a0ec7bf8d3d5dcae6c6611c4a4d1922b37c40e936bc335e4b1d9af00",
        "7b8b8df75205e5522bc715ee26bdb07180d650d2e454ddd541e5b755cfabf45b",
    ),
    "fully_actuated_double_pendulum-random": (
        "1473d820a3f033717af24b46f32092acfad2d8824e9bf37e6eb19e04893deeae",
        "e3fc1edb486de4121e611a801bb723bb083645cc4202c5e061ef5d503b6aa406",
    ),
    "pendulum-paper": (
        "7e94369e9439fdedcbca22b9757075ba980e37faf6fceca264a0101281ee460e",
        "bf5f4c6e2a8204e65d5432b68bf76e9180328cb8258e322b3e9c63aea7f995c1",
    ),
    "pendulum-paper-random": (
        "493ff3ef89d98194b5caa337e05c42ddcc6f5efa9d572307b4b719f0a07d9692",
        "cc94c63ff1fc7bdc986e4cc28b1cd1397579b1a2a8d01c073696379d783ced27",
    ),
    "cartpole-paper": (
        "66011f5bf7b0d1aed0daf617e1ac6ef8dee7b3cad016a7b508dd8490b18cf227",
        "4764987b988721f6980c2d570638ed243409a5f05d42adab382027b1a404b55b",
    ),
    "cartpole-paper-random": (
        "aed28c0ceb5df0a5cc847f818d353c7b78e625fe4405886eae4000fea53a9d32",
        "217c06441d2cdd017f6c9f3b4a69f70f8a86c0a00bb15f6378170c2e27c42e4a",
    ),
    "double_pendulum-paper": (
        "142471f55dbfa4061533b2503de578360a0c21ac6b561678d55102db6eb850ee",
        "090b4b912d5447e7eacc514f655d35f00aca06b2d8eea0d456490f1499b692ef",
    ),
    "double_pendulum-paper-random": (
        "8661bd8847616a8b4dee979347cf1a263bf674c24bb97d37f2811030ff419b3e",
        "1304d0510d8477cb8f2b170540990457a174a43734b36911470f0c9a67997df4",
    ),
}

#: The built-in datasets by name.
BUILTIN: dict[str, BuiltinDataset] = {
    name: BuiltinDataset(
        name=name,
        recipe=recipe,
        sha256=_CHECKSUMS[name][0],
        content_sha256=_CHECKSUMS[name][1],
        n_samples=recipe.n_episodes * (recipe.n_steps + 1),
    )
    for name, recipe in _RECIPES.items()
}


def builtin_names() -> list[str]:
    """Names accepted by :func:`load_builtin`."""
    return list(BUILTIN)


def builtin_root() -> Path:
    """The folder of the built-in files.

    ``$LYAPEST_DATASETS`` if set, else the ``datasets/`` folder of the source
    tree this module was imported from.
    """
    env = os.environ.get("LYAPEST_DATASETS")
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[1] / "datasets"


def find_builtin(name: str) -> BuiltinDataset | None:
    """The built-in dataset of a name, or None.

    Parameters
    ----------
    name : str
        Case-insensitive, ``-`` for ``_`` in the system's name
        (``double-pendulum-rest``) and a trailing ``.npz`` accepted
        (``"Pendulum-Rest"``, ``"pendulum-rest.npz"``).

    Returns
    -------
    BuiltinDataset or None
    """
    key = str(name).strip().lower()
    key = key[:-4] if key.endswith(".npz") else key
    if key in BUILTIN:  # e.g. "pendulum-paper-random"
        return BUILTIN[key]
    system, dash, start = key.rpartition("-")  # "<system>-<start>"
    return BUILTIN.get(system.replace("-", "_") + dash + start)


def _lookup(name: str) -> BuiltinDataset:
    entry = find_builtin(name)
    if entry is None:
        raise ValueError(
            f"unknown built-in dataset {name!r}; available: {', '.join(builtin_names())}"
        )
    return entry


def resolve_dataset(
    spec: str | os.PathLike | TrajectoryDataset, *, name: str = "dataset", verify: bool = True
) -> TrajectoryDataset:
    """A dataset given as a file or a built-in name: the one rule everywhere one is accepted.

    Parameters
    ----------
    spec : str, path-like or TrajectoryDataset
        A dataset (returned as it is), an existing ``.npz``/``.csv`` file
        (:meth:`TrajectoryDataset.load`), or a built-in name
        (:func:`find_builtin`, loaded by :func:`load_builtin`). An existing
        file wins over a built-in name.
    name : str, default="dataset"
        The argument's name in error messages.
    verify : bool, default=True
        Check a built-in file against its checksums (:func:`load_builtin`).

    Returns
    -------
    TrajectoryDataset

    Raises
    ------
    ValueError
        If the spec is neither: ``no such file`` for a path (a ``.npz`` or
        ``.csv`` suffix, or a folder separator), otherwise a message listing
        the built-in names.
    """
    if isinstance(spec, TrajectoryDataset):
        return spec
    path = Path(spec)
    if path.is_file():
        return TrajectoryDataset.load(path)
    entry = find_builtin(str(spec))
    if entry is not None:
        return load_builtin(entry.name, verify=verify)
    text = str(spec)
    if path.is_dir():
        raise ValueError(f"{name}={text!r} is a folder, not a dataset file (.npz or .csv)")
    if path.suffix in (".npz", ".csv") or os.sep in text or "/" in text:
        raise ValueError(f"{name}={text!r}: no such file")
    raise ValueError(
        f"{name}={text!r} is neither a .npz/.csv file nor a built-in dataset "
        f"({', '.join(builtin_names())})"
    )


def builtin_path(name: str, root: str | os.PathLike | None = None) -> Path:
    """Path of a built-in dataset's file (which may not exist)."""
    return Path(builtin_root() if root is None else root) / _lookup(name).filename


def load_builtin(
    name: str, *, root: str | os.PathLike | None = None, verify: bool = True
) -> TrajectoryDataset:
    """Load a built-in dataset and check that it is the recorded one.

    Parameters
    ----------
    name : str
        One of :func:`builtin_names`, e.g. ``"pendulum-rest"``.
    root : str or path-like, optional
        Folder of the files; default :func:`builtin_root`.
    verify : bool, default=True
        Compare the file with its checksums. ``False`` loads whatever is
        there (a file you regenerated on purpose).

    Returns
    -------
    TrajectoryDataset

    Raises
    ------
    ValueError
        If the name is unknown, the file is missing, corrupt or truncated
        (its bytes differ from the recorded file's and it does not load), or
        was regenerated differently (it loads, but its arrays differ from the
        recorded dataset's). The message says how to restore it.
    """
    entry = _lookup(name)
    path = builtin_path(entry.name, root)
    restore = (
        f"restore it with 'git checkout -- datasets/{entry.filename}' or regenerate it "
        f"with 'python datasets/make_datasets.py --only {entry.name}'"
    )
    if not path.is_file():
        raise ValueError(f"built-in dataset {entry.name!r} is missing ({path}); {restore}")
    if not verify or not entry.sha256:
        return TrajectoryDataset.load(path)
    actual = file_digest(path)
    try:
        dataset = TrajectoryDataset.load(path)
    except ValueError as exc:
        raise ValueError(
            f"built-in dataset {entry.name!r} ({path}) is corrupt or truncated: its sha256 "
            f"is {actual[:16]}..., the recorded file's {entry.sha256[:16]}..., and it does "
            f"not load ({exc}); {restore}"
        ) from None
    if actual == entry.sha256:
        return dataset
    content = content_digest(dataset)
    if content != entry.content_sha256:
        raise ValueError(
            f"built-in dataset {entry.name!r} ({path}) was regenerated differently: it loads, "
            f"but its arrays (content sha256 {content[:16]}...) differ from the recorded "
            f"dataset's ({entry.content_sha256[:16]}...), which the reports in docs/reports "
            f"were made with. {restore.capitalize()} on the platform of datasets/README.md, "
            "or pass verify=False to use this file anyway"
        )
    # Same arrays, other bytes (another zlib compressed them): the data are the recorded ones.
    return dataset


# -- compact, reproducible files ---------------------------------------------------------
# A fixed timestamp: np.savez stamps every member with the current time, which
# would give a new file checksum at every regeneration of identical data.
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)


def _canonical(dataset: TrajectoryDataset) -> dict[str, np.ndarray]:
    """The arrays as stored: float32 samples, int32 episode labels, metadata."""
    periods = np.array([np.nan if p is None else p for p in dataset.periods], dtype=np.float64)
    return {
        "states": np.ascontiguousarray(dataset.states, dtype="<f4"),
        "actions": np.ascontiguousarray(dataset.actions, dtype="<f4"),
        "episode_ids": np.ascontiguousarray(dataset.episode_ids, dtype="<i4"),
        "dt": np.float64(dataset.dt),
        "periods": periods,
        "state_names": np.array(dataset.state_names, dtype=str),
        "action_names": np.array(dataset.action_names, dtype=str),
        "format_version": np.int64(FORMAT_VERSION),
    }


def content_digest(dataset: TrajectoryDataset) -> str:
    """SHA-256 of a dataset's arrays at the stored precision (float32 samples).

    Independent of how the file was compressed; two recordings give the same
    digest exactly when their stored arrays are identical.

    Parameters
    ----------
    dataset : TrajectoryDataset

    Returns
    -------
    str
        64 hex digits.
    """
    h = hashlib.sha256()
    for key, arr in _canonical(dataset).items():
        arr = np.asarray(arr)
        h.update(f"{key}:{arr.dtype.str}:{arr.shape};".encode())
        h.update(arr.tobytes() if arr.dtype.kind != "U" else "\0".join(arr.tolist()).encode())
    return h.hexdigest()


def file_digest(path: str | os.PathLike) -> str:
    """SHA-256 of a file's bytes, 64 hex digits."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def save_compact(
    dataset: TrajectoryDataset, path: str | os.PathLike, *, meta: dict | None = None
) -> None:
    """Write a dataset as a compressed ``.npz`` of float32 samples, reproducibly.

    The layout is :meth:`TrajectoryDataset.save`'s (so
    :meth:`TrajectoryDataset.load` reads it), with samples in float32 (7
    significant digits: on the double pendulum the sample-based SuPLE
    ranking at held-out states is the same to 4 digits as from float64
    data), deflate compression and fixed member timestamps, so that the
    same data give the same bytes. Written atomically.

    Parameters
    ----------
    dataset : TrajectoryDataset
    path : str or path-like
        Ends in ``.npz``.
    meta : dict, optional
        JSON-serialisable provenance stored as the string array ``meta``.
    """
    path = Path(path)
    if path.suffix.lower() != ".npz":
        raise ValueError(f"cannot save to {str(path)!r}: the extension must be .npz")
    arrays = _canonical(dataset)
    if meta is not None:
        arrays["meta"] = np.array(json.dumps(meta, sort_keys=True))
    with atomic_path(path) as tmp, zipfile.ZipFile(tmp, "w") as zf:
        for key, arr in arrays.items():
            buf = io.BytesIO()
            np.lib.format.write_array(buf, np.asarray(arr), allow_pickle=False)
            info = zipfile.ZipInfo(f"{key}.npy", date_time=_ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            zf.writestr(info, buf.getvalue(), compresslevel=9)


def recipe_meta(name: str) -> dict:
    """Provenance stored in a built-in file: its name and recipe."""
    entry = _lookup(name)
    return {"name": entry.name, "recipe": asdict(entry.recipe)}
