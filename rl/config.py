"""The options of one training run, checked once: :class:`TrainConfig`.

:func:`rl.train.train` runs a config, ``suple sweep`` builds many
(:mod:`rl.sweep`), and :mod:`rl.runs` reads them back from run folders
(``config.json``). It lives apart from the training loop so that reading a run
needs no training code, and no module imports its own importer.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from lyapest.predictors import PREDICTORS
from lyapest.validation import check_int, check_option, check_real
from rl import tasks
from rl.algorithms import check_algorithm
from rl.evaluate import N_TEST_TRAJECTORIES, SUCCESS_THRESHOLD
from rl.rewards import LYAPUNOV_REWARDS, REWARDS, SOURCES
from rl.trust_rewards import check_trust

__all__ = ["TrainConfig"]

#: The rewards that have a source (model, dataset, online).


@dataclass(frozen=True)
class TrainConfig:
    """Every option of one training run.

    Defaults are the settings of ``docs/rl.md`` (calibration): the paper's
    public SAC settings where it has them, 64×64 networks instead of
    stable-baselines3's 256×256 (2.2× faster on one CPU core, and enough for
    these 3-6 dimensional observations).

    ``algorithm`` picks the implementation (:mod:`rl.algorithms`), not the
    method: ``"sac"`` (stable-baselines3, PyTorch; the default) or
    ``"sbx-sac"`` (SBX, JAX; the same SAC, 2.5-3× faster on a CPU).

    Parameters
    ----------
    system : {"pendulum", "cartpole", "double_pendulum"}
    reward : {"quadratic", "sparse", "suple", "maxle"}
    profile : {"physical", "paper"}, default="physical"
        The task profile (:mod:`rl.profiles`): system variant, integrator,
        limits, resets, reward forms and default dataset. Runs recorded
        before profiles existed read as the task's ``legacy_profile``
        (``"physical"``; the double pendulum's ``"elbow"``).
    algorithm : {"sac", "sbx-sac"}, default="sac"
        The SAC implementation, :data:`rl.algorithms.ALGORITHMS`.
    source : {"model", "dataset", "online"}, optional
        Only for ``suple``/``maxle`` (default ``"model"``); must be ``None``
        for ``quadratic``/``sparse``.
    seed : int, default=0
    total_steps : int, default=100_000
        Environment steps (transitions), summed over the environments.
    n_envs : int, default=1
        Environments stepped together as one batch
        (:class:`rl.vec_env.BatchedVecEnv`): each SAC step collects ``n_envs``
        transitions, so ``gradient_steps = n_envs`` keeps one update per
        transition. The step counts (``total_steps``, ``eval_every``,
        ``checkpoint_every``, ``refit_every``) must be multiples of it.
    random_reset : bool, default=False
        Train from random states (auxiliary exploration) instead of the
        profile's reset; tests always start from the profile's reset.
    dataset : str, optional
        ``source="dataset"``: a ``.npz``/``.csv`` file or a built-in name
        (:func:`lyapest.datasets.load_builtin`); default the profile's
        (``"<system>-rest"``; ``paper``: ``"<system>-paper"``).
    horizon_seconds : float, optional
        Horizon of the Lyapunov rewards; default 0.4 s (pendulum, cart-pole),
        2 s (double pendulum), as in the paper.
    grid : int, optional
        Points per coordinate of the reward's landscape; default
        the task's ``reward_grid`` (model, dataset) or ``online_grid``
        (online), :mod:`rl.tasks`.
    refit_every : int, default=5000
        ``source="online"``: steps between refits on the replay buffer (K).
    trust : str, default="none"
        ``source="dataset"`` or ``"online"``: what the reward pays outside
        the data's coverage, :data:`rl.trust_rewards.TRUST_OPTIONS`; any
        other than ``"none"`` appends ``+TRUST`` to the label.
    predictor : {"local_fit", "blend", "lattice"}, optional
        ``source="dataset"`` or ``"online"``: how the data landscape predicts
        at the grid's states (:class:`lyapest.SampleLyapunov`'s ``predictor``);
        default the data landscapes' (:func:`lyapest.landscape.data_estimator_params`,
        the blend). Any other appends ``@PREDICTOR`` to the label.
    env_options : mapping, optional
        Extra keywords of the environment, e.g. ``{"max_torque": 1.25}``.
    learning_rate : float, default=4.04e-4
        The paper's.
    gamma : float, default=0.9707
        The paper's.
    net_arch : tuple of int, default=(64, 64)
        Hidden layers of the actor and of each critic.
    batch_size : int, default=256
    buffer_size : int, default=1_000_000
        Larger than any run here: nothing is ever evicted.
    learning_starts : int, default=1000
        Random-action steps (5 episodes) before the first update; the online
        reward's first fit comes then.
    train_freq, gradient_steps : int, default=1
        One update per environment step.
    tau : float, default=0.005
        Target-network averaging (stable-baselines3's default).
    eval_every : int, default=5000
        Steps between evaluations on the test trajectories.
    eval_trajectories : int, default=5
    checkpoint_every : int, default=10_000
        Steps between kept checkpoints; a multiple of ``eval_every`` so that
        every checkpoint has its evaluation.
    success_threshold : float, default=0.2
        rad, :data:`rl.evaluate.SUCCESS_THRESHOLD`.
    run_dir : str, optional
        Default ``runs/<system>/<label>/seed<seed>``.
    progress : bool, default=True
        A tqdm progress bar on stderr.

    Raises
    ------
    ValueError
        Naming the field, the value and what is expected.

    Examples
    --------
    >>> TrainConfig(system="pendulum", reward="suple").label
    'suple-model'
    >>> TrainConfig(system="pendulum", reward="quadratic", gamma=1.5)
    Traceback (most recent call last):
    ...
    ValueError: gamma=1.5 must be in (0, 1)
    """

    system: str = "pendulum"
    reward: str = "quadratic"
    profile: str = "physical"
    algorithm: str = "sac"
    source: str | None = None
    seed: int = 0
    total_steps: int = 100_000
    n_envs: int = 1
    random_reset: bool = False
    dataset: str | None = None
    horizon_seconds: float | None = None
    grid: int | None = None
    refit_every: int = 5000
    trust: str = "none"
    predictor: str | None = None
    env_options: Mapping[str, Any] = field(default_factory=dict)
    learning_rate: float = 4.04e-4
    gamma: float = 0.9707
    net_arch: tuple[int, ...] = (64, 64)
    batch_size: int = 256
    buffer_size: int = 1_000_000
    learning_starts: int = 1000
    train_freq: int = 1
    gradient_steps: int = 1
    tau: float = 0.005
    eval_every: int = 5000
    eval_trajectories: int = N_TEST_TRAJECTORIES
    checkpoint_every: int = 10_000
    success_threshold: float = SUCCESS_THRESHOLD
    run_dir: str | None = None
    progress: bool = True

    def __post_init__(self) -> None:
        set_ = object.__setattr__  # frozen: normalise through the back door, once
        if self.system not in tasks.TASKS:
            raise ValueError(
                f"system={self.system!r} is unknown; valid systems: {', '.join(tasks.TASKS)}"
            )
        set_(self, "profile", tasks.get(self.system).profile(self.profile).name)
        if self.reward not in REWARDS:
            raise ValueError(
                f"reward={self.reward!r} is unknown; valid rewards: {', '.join(REWARDS)}"
            )
        check_algorithm(self.algorithm)
        if self.reward in LYAPUNOV_REWARDS:
            set_(self, "source", "model" if self.source is None else self.source)
            if self.source not in SOURCES:
                raise ValueError(
                    f"source={self.source!r} is unknown; valid sources: {', '.join(SOURCES)}"
                )
        elif self.source is not None:
            raise ValueError(
                f"source={self.source!r} applies only to suple and maxle, not to "
                f"reward={self.reward!r}; leave it out"
            )
        if self.dataset is not None and self.source != "dataset":
            raise ValueError(f"dataset={self.dataset!r} applies only to source='dataset'")
        check_trust(self.trust)
        if self.trust != "none" and self.source not in ("dataset", "online"):
            raise ValueError(
                f"trust={self.trust!r} applies only to source='dataset' or 'online', "
                f"not to source={self.source!r}; leave it out"
            )
        if self.predictor is not None:
            if self.source not in ("dataset", "online"):
                raise ValueError(
                    f"predictor={self.predictor!r} applies only to source='dataset' or "
                    f"'online', not to source={self.source!r}; leave it out"
                )
            check_option(self.predictor, "predictor", options=PREDICTORS)
        for name in _INT_FIELDS:
            low = 0 if name in ("seed", "learning_starts") else 1
            set_(self, name, _as_int(getattr(self, name), name, low))
        for name, limits in _REAL_FIELDS.items():
            set_(self, name, check_real(getattr(self, name), name, **limits))
        if self.horizon_seconds is not None:
            set_(
                self,
                "horizon_seconds",
                check_real(self.horizon_seconds, "horizon_seconds", 0, low_inclusive=False),
            )
        if self.grid is not None:
            set_(self, "grid", _as_int(self.grid, "grid", 3))
        arch = self.net_arch
        if isinstance(arch, str | bytes) or not isinstance(arch, Sequence) or not arch:
            raise ValueError(f"net_arch={arch!r} must be a non-empty list of layer widths")
        set_(self, "net_arch", tuple(_as_int(w, "net_arch", 1) for w in arch))
        if not isinstance(self.env_options, Mapping):
            raise ValueError(f"env_options={self.env_options!r} must be a mapping of keywords")
        set_(self, "env_options", dict(self.env_options))
        for name in ("random_reset", "progress"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name}={getattr(self, name)!r} must be true or false")
        if self.checkpoint_every % self.eval_every:
            raise ValueError(
                f"checkpoint_every={self.checkpoint_every} must be a multiple of "
                f"eval_every={self.eval_every}, so that every checkpoint is evaluated"
            )
        counts = ["total_steps", "eval_every", "checkpoint_every"]
        counts += ["refit_every"] if self.source == "online" else []
        for name in counts:
            if getattr(self, name) % self.n_envs:
                raise ValueError(
                    f"{name}={getattr(self, name)} must be a multiple of n_envs={self.n_envs}: "
                    f"each step collects {self.n_envs} transitions"
                )
        episode = tasks.get(self.system).profile(self.profile).episode_steps
        if self.source == "online" and self.learning_starts < episode:
            raise ValueError(
                f"learning_starts={self.learning_starts} must be at least one episode "
                f"({episode} steps) for source='online': the first fit needs data"
            )
        if self.total_steps <= self.learning_starts:
            # SAC only collects data for its first learning_starts steps.
            raise ValueError(
                f"total_steps={self.total_steps} would train nothing: SAC starts learning "
                f"after learning_starts={self.learning_starts} steps; give more steps or "
                "a smaller learning_starts"
            )

    @property
    def cell(self) -> str:
        """The reward and its source as a sweep file names them, e.g. ``"suple-online"``."""
        return self.reward if self.source is None else f"{self.reward}-{self.source}"

    @property
    def label(self) -> str:
        """:attr:`cell` with the trust option and predictor, e.g. ``"suple-dataset+cap"``.

        ``"suple-online"``, ``"suple-dataset+cap"``, ``"suple-online@lattice"``.
        """
        label = self.cell if self.trust == "none" else f"{self.cell}+{self.trust}"
        return label if self.predictor is None else f"{label}@{self.predictor}"

    @property
    def path(self) -> Path:
        """The run folder: ``run_dir`` or ``runs/<system>[-<profile>]/<label>/seed<seed>``.

        The profile is in the name unless it is ``physical`` (the folders of
        runs made before profiles existed).
        """
        if self.run_dir is not None:
            return Path(self.run_dir)
        task = self.system if self.profile == "physical" else f"{self.system}-{self.profile}"
        return Path("runs") / task / self.label / f"seed{self.seed}"

    def env_kwargs(self) -> dict[str, Any]:
        """Keywords of the environment, for training and for the test trajectories."""
        return {**self.env_options, "profile": self.profile}

    def to_dict(self) -> dict[str, Any]:
        """The fields, JSON-ready."""
        out = dataclasses.asdict(self)
        out["net_arch"] = list(self.net_arch)
        return out

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> TrainConfig:
        """Build a config from a mapping, naming any unknown key.

        Parameters
        ----------
        values : mapping
            Field names to values (e.g. read from JSON or YAML).

        Returns
        -------
        TrainConfig
        """
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(values) - names)
        if "profile" not in values and values.get("system") in tasks.TASKS:
            # Written before profiles existed: the task it ran then.
            values = {**values, "profile": tasks.TASKS[values["system"]].legacy_profile}
        if unknown:
            raise ValueError(
                f"unknown option(s) {', '.join(map(repr, unknown))}; "
                f"valid: {', '.join(sorted(names))}"
            )
        return cls(**values)

    def differences(self, other: TrainConfig) -> list[str]:
        """``"name: ours vs theirs"`` for each field that matters and differs.

        ``progress`` and ``run_dir`` are ignored: they do not change a run.
        """
        ours, theirs = self.to_dict(), other.to_dict()
        return [
            f"{k}: {ours[k]!r} vs {theirs[k]!r}"
            for k in ours
            if k not in ("progress", "run_dir") and ours[k] != theirs[k]
        ]


_INT_FIELDS = (
    "seed",
    "total_steps",
    "n_envs",
    "refit_every",
    "batch_size",
    "buffer_size",
    "learning_starts",
    "train_freq",
    "gradient_steps",
    "eval_every",
    "eval_trajectories",
    "checkpoint_every",
)
# name: the limits of check_real (lower bounds exclusive; gamma < 1 too, so that
# returns stay finite).
_REAL_FIELDS = {
    "learning_rate": {"low": 0, "low_inclusive": False},
    "gamma": {"low": 0, "high": 1, "low_inclusive": False, "high_inclusive": False},
    "tau": {"low": 0, "high": 1, "low_inclusive": False},
    "success_threshold": {"low": 0, "low_inclusive": False},
}


def _as_int(value, name: str, low: int) -> int:
    """A whole number ``>= low`` (an integral float such as 1e5 from YAML is accepted)."""
    return check_int(value, name, low, integral_float=True)
