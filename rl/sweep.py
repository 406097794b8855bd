r"""Many training runs from one YAML file: ``suple sweep CONFIG.yaml``.

A sweep is the product systems × rewards × seeds, every run a
:func:`rl.train.train` call with the same SAC settings, submitted to a
:class:`concurrent.futures.Executor`: a :class:`~concurrent.futures.ProcessPoolExecutor`
by default (``workers`` processes, each training with one torch and one BLAS
thread), or a Dask cluster's (``--dask ADDRESS``: ``distributed.Client(ADDRESS)
.get_executor()``; start its workers with ``--nthreads 1``, and give them the
results folder on a shared file system).

The YAML file::

    results_dir: runs/sweep_pendulum_cartpole   # relative to the current folder
    systems: [pendulum, cartpole]
    rewards: [suple-model, suple-dataset, suple-online, maxle-dataset, quadratic, sparse]
    seeds: 3                 # or a list: [0, 1, 2]
    total_steps: 100000
    workers: 2               # processes (ignored with --dask)
    train:                   # any other field of rl.train.TrainConfig
      eval_every: 5000

``rewards`` entries are ``reward`` or ``reward-source``; a bare ``suple`` or
``maxle`` is expanded over ``sources`` (default ``[model]``), so
``rewards: [suple]`` with ``sources: [model, dataset]`` gives both.
``train.dataset`` (a file or built-in name, or a mapping from system to one)
goes to the ``source="dataset"`` runs only; without it they read the
built-in ``<system>-rest``. ``train.horizon_seconds`` may also be a mapping
from system to a horizon (each system's SuPLE landscape has its own
time scale; ``docs/rl.md``), e.g. ``{pendulum: 1.0, cartpole: 2.0}``.

Each run lives in ``results_dir/<system>/<label>/seed<seed>``. Stopping a
sweep (Ctrl-C, a killed process, a lost machine) loses at most the runs in
flight: run the same command again and finished runs (their
``result.json``) are skipped, unfinished ones restart cleanly
(:mod:`rl.train`). Every value is checked before anything runs; an error
names the key.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import itertools
import json
import math
import multiprocessing
import os
import signal
import threading
import time
import traceback
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tqdm.auto import tqdm

from rl import tasks
from rl.rewards import REWARDS, SOURCES, TASK_REWARDS
from rl.train import RESULT_FILE, TrainConfig

__all__ = ["SweepConfig", "SweepReport", "run_sweep", "parse_label"]

_KEYS = (
    "results_dir",
    "systems",
    "rewards",
    "sources",
    "seeds",
    "total_steps",
    "workers",
    "train",
)
#: How long ``--dask`` waits for the scheduler before giving up.
DASK_CONNECT_TIMEOUT = "10s"
# Fields the sweep sets itself, per run or from its own keys.
_OWNED = ("system", "reward", "source", "seed", "run_dir", "progress", "total_steps")


def parse_label(label: str, sources: Sequence[str] = ("model",)) -> list[tuple[str, str | None]]:
    """The (reward, source) cells a ``rewards`` entry stands for.

    Parameters
    ----------
    label : str
        ``"quadratic"``, ``"suple-online"``, or a bare ``"suple"``.
    sources : sequence of str, default=("model",)
        Sources a bare ``suple``/``maxle`` is expanded over.

    Returns
    -------
    list of (str, str or None)

    Examples
    --------
    >>> parse_label("suple", ["model", "online"])
    [('suple', 'model'), ('suple', 'online')]
    >>> parse_label("sparse")
    [('sparse', None)]
    """
    if not isinstance(label, str):
        raise ValueError(f"{label!r} must be a string such as 'suple-model' or 'quadratic'")
    reward, _, source = label.strip().lower().partition("-")
    if reward not in REWARDS:
        raise ValueError(
            f"{label!r}: unknown reward {reward!r}; valid rewards: {', '.join(REWARDS)}"
        )
    if reward in TASK_REWARDS:
        if source:
            raise ValueError(f"{label!r}: {reward} takes no source")
        return [(reward, None)]
    if source and source not in SOURCES:
        raise ValueError(
            f"{label!r}: unknown source {source!r}; valid sources: {', '.join(SOURCES)}"
        )
    return [(reward, s) for s in ([source] if source else sources)]


@dataclass(frozen=True)
class SweepConfig:
    """A sweep: its runs and where they go.

    Parameters
    ----------
    results_dir : str or Path
    systems : sequence of str
    rewards : sequence of str
        Entries as for :func:`parse_label`.
    seeds : int or sequence of int
        A count ``n`` means seeds ``0..n-1``.
    sources : sequence of str, default=("model",)
        Sources of bare ``suple``/``maxle`` entries.
    total_steps : int, optional
        Steps per run; default :class:`rl.train.TrainConfig`'s.
    workers : int, default=2
        Processes of the default executor.
    train : mapping, optional
        Other :class:`rl.train.TrainConfig` fields, the same for every run.

    Raises
    ------
    ValueError
        For a bad value; the message names the key.
    """

    results_dir: Path
    systems: tuple[str, ...]
    rewards: tuple[str, ...]
    seeds: tuple[int, ...]
    sources: tuple[str, ...] = ("model",)
    total_steps: int | None = None
    workers: int = 2
    train: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "results_dir", Path(_check_str(self.results_dir, "results_dir")))
        for key in ("systems", "rewards", "sources"):
            set_(self, key, _str_list(getattr(self, key), key))
        set_(self, "seeds", _seed_list(self.seeds))
        for system in self.systems:
            if system not in tasks.TASKS:
                raise ValueError(
                    f"systems: unknown system {system!r}; valid systems: {', '.join(tasks.TASKS)}"
                )
        if not _whole(self.workers, 1):
            raise ValueError(f"workers: {self.workers!r} must be a whole number >= 1")
        if self.total_steps is not None and not _whole(self.total_steps, 1):
            raise ValueError(f"total_steps: {self.total_steps!r} must be a whole number >= 1")
        if not isinstance(self.train, Mapping):
            raise ValueError(f"train: {self.train!r} must be a mapping of TrainConfig fields")
        owned = sorted(set(self.train) & set(_OWNED))
        if owned:
            raise ValueError(
                f"train: {', '.join(owned)} set by the sweep itself; use the top-level keys "
                "systems, rewards, seeds, total_steps"
            )
        set_(self, "train", dict(self.train))
        for i, label in enumerate(self.rewards):
            try:
                parse_label(label, self.sources)
            except ValueError as exc:
                raise ValueError(f"rewards[{i}]: {exc}") from None
        self.runs()  # every run's TrainConfig is checked now, not when it starts

    @classmethod
    def from_mapping(cls, values: Any, where: str = "the sweep config") -> SweepConfig:
        """Build a sweep from parsed YAML, naming unknown or missing keys.

        Parameters
        ----------
        values : mapping
        where : str
            Name of the source, for messages.

        Returns
        -------
        SweepConfig
        """
        if not isinstance(values, Mapping):
            raise ValueError(f"{where} must be a YAML mapping of keys ({', '.join(_KEYS)})")
        unknown = sorted(set(map(str, values)) - set(_KEYS))
        if unknown:
            raise ValueError(
                f"{where}: unknown key(s) {', '.join(unknown)}; valid keys: {', '.join(_KEYS)}"
            )
        missing = [k for k in ("results_dir", "systems", "rewards", "seeds") if k not in values]
        if missing:
            raise ValueError(f"{where}: missing key(s) {', '.join(missing)}")
        try:
            return cls(**values)
        except ValueError as exc:
            raise ValueError(f"{where}: {exc}") from None

    @classmethod
    def from_yaml(cls, path: str | os.PathLike) -> SweepConfig:
        """Read a sweep from a YAML file.

        Parameters
        ----------
        path : str or PathLike

        Returns
        -------
        SweepConfig

        Raises
        ------
        ValueError
            If the file is missing, is not YAML, or holds a bad value.
        """
        import yaml

        path = Path(path)
        if path.is_dir():
            raise ValueError(f"sweep config {path} is a folder; give its YAML file")
        if not path.is_file():
            raise ValueError(f"sweep config {path}: no such file")
        try:
            values = yaml.safe_load(path.read_text())
        except yaml.YAMLError as exc:
            raise ValueError(f"{path} is not valid YAML: {exc}") from None
        return cls.from_mapping(values, where=str(path))

    def subset(
        self, rewards: Sequence[str] | None = None, seeds: Sequence[int] | None = None
    ) -> SweepConfig:
        """The same sweep narrowed to some of its rewards and seeds.

        The runs keep their folders, so a subset run now is skipped when the
        whole sweep runs later (and the other way round).

        Parameters
        ----------
        rewards : sequence of str, optional
            Run labels such as ``"suple-online"`` or ``"sparse"`` (all when
            omitted); a bare ``suple`` entry of the file offers one per source.
        seeds : sequence of int, optional
            Seeds from :attr:`seeds` (all when omitted).

        Returns
        -------
        SweepConfig

        Raises
        ------
        ValueError
            If a reward or seed is not in the sweep.
        """
        values = {}
        if rewards is not None:
            # Run label (with a trust suffix, "suple-dataset+cap") -> the cell's
            # own entry ("suple-dataset"), which is what the file's rewards hold.
            cells = {run.label: run.cell for run in self.runs()}
            labels = list(cells)  # file order
            unknown = [r for r in rewards if r not in cells]
            if unknown:
                raise ValueError(
                    f"reward(s) {', '.join(unknown)} not in this sweep; its rewards: "
                    f"{', '.join(labels)}"
                )
            values["rewards"] = tuple(cells[label] for label in labels if label in rewards)
        if seeds is not None:
            unknown = [str(s) for s in seeds if s not in self.seeds]
            if unknown:
                raise ValueError(
                    f"seed(s) {', '.join(unknown)} not in this sweep; its seeds: "
                    f"{', '.join(map(str, self.seeds))}"
                )
            values["seeds"] = tuple(s for s in self.seeds if s in seeds)
        return dataclasses.replace(self, **values)

    def runs(self) -> list[TrainConfig]:
        """Every run's configuration, systems outermost, seeds innermost."""
        shared = dict(self.train)
        dataset = shared.pop("dataset", None)
        horizon = shared.pop("horizon_seconds", None)
        if self.total_steps is not None:
            shared["total_steps"] = self.total_steps
        cells = [cell for label in self.rewards for cell in parse_label(label, self.sources)]
        out = []
        for system, (reward, source), seed in itertools.product(self.systems, cells, self.seeds):
            values = {"system": system, "reward": reward, "source": source, "seed": seed}
            values.update(progress=False, **shared)
            if source == "dataset" and dataset is not None:
                values["dataset"] = _per_system(dataset, system, "dataset")
            if horizon is not None:
                values["horizon_seconds"] = _per_system(horizon, system, "horizon_seconds")
            try:
                config = TrainConfig.from_dict(values)
            except ValueError as exc:
                raise ValueError(f"train: {exc}") from None
            run_dir = self.results_dir / system / config.label / f"seed{seed}"
            out.append(dataclasses.replace(config, run_dir=str(run_dir)))
        return out


@dataclass(frozen=True)
class SweepReport:
    """What :func:`run_sweep` did.

    Attributes
    ----------
    finished : list of str
        Run folders trained now.
    skipped : list of str
        Run folders that had finished before.
    failed : dict of str to str
        Run folder to the error that stopped it.
    """

    finished: list[str]
    skipped: list[str]
    failed: dict[str, str]

    @property
    def ok(self) -> bool:
        """True when no run failed."""
        return not self.failed


#: A pool worker's Ctrl-C state: whether a run is training now, whether Ctrl-C came.
_WORKER = {"running": False, "interrupted": False}


def _worker_sigint(signum, frame) -> None:
    """SIGINT in a pool worker: stop the run in flight, and start no other.

    Without this, the pool's worker would catch the run's KeyboardInterrupt,
    report it and train the next run it had already been handed. A second
    signal (Ctrl-C reaches the whole process group, then the sweep passes it
    on) is ignored so that it cannot break the first one's clean-up; an idle
    worker only records it, as an exception there would kill the worker.
    """
    if _WORKER["interrupted"]:
        return
    _WORKER["interrupted"] = True
    if _WORKER["running"]:
        raise KeyboardInterrupt


def _exit_with_parent(parent_pid: int, period: float = 2.0) -> None:
    """Worker initializer: end this worker when the sweep process is gone.

    A sweep killed by a signal cannot shut its pool down, and a worker left
    behind would keep training into a run folder that the next sweep
    restarts; so each worker watches its parent and exits when it changes.
    It also installs :func:`_worker_sigint`, so that Ctrl-C stops the sweep
    within moments instead of after the runs the pool had queued.
    """
    signal.signal(signal.SIGINT, _worker_sigint)

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(period)
        os._exit(1)

    threading.Thread(target=watch, daemon=True, name="exit-with-parent").start()


def run_sweep(
    sweep: SweepConfig,
    *,
    executor: concurrent.futures.Executor | None = None,
    dask_address: str | None = None,
    progress: bool = True,
) -> SweepReport:
    """Train every unfinished run of a sweep.

    Parameters
    ----------
    sweep : SweepConfig
    executor : concurrent.futures.Executor, optional
        Where the runs go; default a process pool of ``sweep.workers``
        (``spawn``ed: no forked torch state).
    dask_address : str, optional
        Instead, a Dask scheduler's address (``tcp://host:8786``): the runs go
        to ``distributed.Client(dask_address).get_executor()``.
    progress : bool, default=True
        A progress bar over the runs.

    Returns
    -------
    SweepReport
        A run that fails is reported there; the others go on.
    """
    runs = sweep.runs()
    todo: list[TrainConfig] = []
    skipped: list[str] = []
    finished: list[str] = []
    failed: dict[str, str] = {}
    for config in runs:
        stored = _stored_config(config)
        if stored is None:
            todo.append(config)
        elif config.differences(stored):
            # Retraining would overwrite a result someone may rely on: report it.
            failed[str(config.path)] = (
                f"holds a finished run of another configuration "
                f"({'; '.join(config.differences(stored))})"
            )
        else:
            skipped.append(str(config.path))
    if not todo:
        return SweepReport(finished, skipped, failed)
    client = None
    own_executor = executor is None
    if executor is None and dask_address is not None:
        client = _dask_client(dask_address)
        executor = client.get_executor(pure=False)
    elif executor is None:
        executor = concurrent.futures.ProcessPoolExecutor(
            min(sweep.workers, len(todo)),
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_exit_with_parent,
            initargs=(os.getpid(),),
        )
    bar = tqdm(total=len(todo), unit="run", desc="sweep", disable=not progress)
    futures: dict[concurrent.futures.Future, str] = {}
    interrupted = False
    try:
        futures = {executor.submit(run_one, c.to_dict()): str(c.path) for c in todo}
        for future in concurrent.futures.as_completed(futures):
            path = futures[future]
            try:
                outcome = future.result()
            except Exception as exc:  # a crashed worker process, a lost Dask worker
                outcome = {"error": f"{type(exc).__name__}: {exc}"}
            if "error" in outcome:
                failed[path] = outcome["error"]
                bar.write(f"suple: run {path} failed: {outcome['error'].splitlines()[-1]}")
            else:
                finished.append(path)
                bar.set_postfix_str(f"last: {path} test error {outcome['test_error']:.3f}")
            bar.update(1)
    except KeyboardInterrupt:
        interrupted = True
        raise
    finally:
        bar.close()
        # On Ctrl-C: drop the runs not started yet; a killed run restarts next time.
        if client is not None:
            for future in futures:
                future.cancel()
            client.close()
        elif own_executor:
            if interrupted:
                _interrupt_workers(executor)
            executor.shutdown(wait=True, cancel_futures=True)
    return SweepReport(finished, skipped, failed)


def _interrupt_workers(executor: concurrent.futures.Executor) -> None:
    """Pass Ctrl-C on to a process pool's workers (it may have reached only the sweep).

    The pool hands each worker its next run before the current one ends, and
    cancelling futures cannot take those back; a worker that has seen SIGINT
    returns them untrained (:func:`run_one`).
    """
    # ProcessPoolExecutor keeps its processes in a private mapping; with
    # another executor there is nothing to signal here.
    for process in dict(getattr(executor, "_processes", None) or {}).values():
        try:
            os.kill(process.pid, signal.SIGINT)
        except (OSError, AttributeError, TypeError):
            pass  # already gone


def run_one(config: Mapping[str, Any]) -> dict[str, Any]:
    """Train one run in a worker; errors come back as values, not exceptions.

    Parameters
    ----------
    config : mapping
        :meth:`rl.train.TrainConfig.to_dict` of the run.

    Returns
    -------
    dict
        ``{"run_dir", "test_error", "success_rate", "skipped"}`` or
        ``{"run_dir", "error"}`` (the error with its traceback).
    """
    from threadpoolctl import threadpool_limits

    from rl.train import train

    run_dir = str(config.get("run_dir"))
    if _WORKER["interrupted"]:
        return {"run_dir": run_dir, "error": "not started: the sweep was interrupted"}
    try:
        _WORKER["running"] = True
        # One BLAS thread too: landscapes and refits use LAPACK, and the
        # workers already fill the cores.
        with threadpool_limits(1):
            result = train(TrainConfig.from_dict(config))
    except KeyboardInterrupt:
        return {"run_dir": run_dir, "error": "interrupted (restarts on the next sweep)"}
    except Exception:
        return {"run_dir": run_dir, "error": traceback.format_exc()}
    finally:
        _WORKER["running"] = False
    return {
        "run_dir": run_dir,
        "test_error": result.test_error,
        "success_rate": result.success_rate,
        "skipped": result.skipped,
    }


def _stored_config(config: TrainConfig) -> TrainConfig | None:
    """The configuration of the finished run in ``config``'s folder, if any."""
    path = config.path / RESULT_FILE
    if not path.is_file():
        return None
    return TrainConfig.from_dict(json.loads(path.read_text())["config"])


def _dask_client(address: str):
    try:
        from distributed import Client
    except ImportError:
        raise ImportError(
            "--dask needs dask's distributed scheduler: pip install 'lyapest[dask]'"
        ) from None
    try:
        return Client(address, timeout=DASK_CONNECT_TIMEOUT)
    except OSError as exc:
        raise ValueError(f"cannot reach the Dask scheduler at {address!r}: {exc}") from None


# -- validation helpers ---------------------------------------------------------------
def _per_system(value, system: str, key: str):
    """``train.<key>``: one value for every system, or a mapping by system."""
    if not isinstance(value, Mapping):
        return value
    if system not in value:
        raise ValueError(f"train: {key} has no entry for system {system!r}")
    return value[system]


def _whole(value, low: int) -> bool:
    ok = isinstance(value, int | float) and not isinstance(value, bool)
    return ok and math.isfinite(value) and value == int(value) and value >= low


def _check_str(value, key: str) -> str:
    if not isinstance(value, str | os.PathLike) or not str(value).strip():
        raise ValueError(f"{key}: {value!r} must be a folder path")
    return str(value)


def _str_list(value, key: str) -> tuple[str, ...]:
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, Sequence) or not value or not all(isinstance(v, str) for v in value):
        raise ValueError(f"{key}: {value!r} must be a non-empty list of names")
    return tuple(value)


def _seed_list(value) -> tuple[int, ...]:
    if _whole(value, 1):
        return tuple(range(int(value)))
    if (
        isinstance(value, Sequence)
        and not isinstance(value, str)
        and value
        and all(_whole(v, 0) for v in value)
    ):
        seeds = tuple(int(v) for v in value)
        if len(set(seeds)) != len(seeds):
            raise ValueError(f"seeds: {list(value)!r} repeats a seed")
        return seeds
    raise ValueError(f"seeds: {value!r} must be a count >= 1 or a list of whole numbers >= 0")
