"""The SAC implementations a run can train with, behind one small interface.

Both are Soft Actor-Critic (Haarnoja et al. 2018) with the same
hyperparameters, the stable-baselines3 API, replay buffer, callbacks and
checkpoint format; they differ in the array library that does the update:

============  ==========================================  =====================
name          implementation                              pendulum, 1 env,
                                                          steps/s of CPU time
============  ==========================================  =====================
``sac``       :class:`stable_baselines3.SAC` (PyTorch)    185
``sbx-sac``   :class:`sbx.SAC` (JAX, one jit-compiled     373
              update; ``pip install sbx-rl``)
============  ==========================================  =====================

The update dominates SB3's SAC on a CPU (about 4 ms for 64×64 networks and
batch 256, against 0.6-1.7 ms for an environment step); SBX compiles actor,
critic, entropy and target updates into one XLA program. The rates above are
``benchmarks/bench_train.py``'s, both measured in the same run (docs/rl.md:
1.7-2.0× with one environment, 4.4-5.1× with 8 batched ones, quiet machine). Every reward
of an experiment uses the same algorithm.

Threads. A process that trains or loads a model computes with one thread
(:func:`one_thread`): torch via :func:`torch.set_num_threads`, XLA via
``XLA_FLAGS`` (set before JAX starts its CPU backend; if the process started
JAX earlier, its threads stay). On a small shared machine a second thread
per process nearly stalls training, and a process pool parallelises runs.
"""

from __future__ import annotations

import os
from typing import Any

__all__ = ["ALGORITHMS", "check_algorithm", "make_agent", "load_agent", "versions", "one_thread"]

#: Names accepted by :func:`make_agent`.
ALGORITHMS: tuple[str, ...] = ("sac", "sbx-sac")

# XLA's CPU client: one Eigen thread, one intra-op thread.
_XLA_ONE_THREAD = "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"


def check_algorithm(name: str) -> None:
    """Raise a ValueError naming the valid algorithms unless ``name`` is one."""
    if name not in ALGORITHMS:
        raise ValueError(
            f"algorithm={name!r} is unknown; valid algorithms: {', '.join(ALGORITHMS)}"
        )


def one_thread() -> None:
    """Limit this process to one compute thread in torch and in XLA (JAX).

    Call before torch does any work and before JAX starts; both are set,
    whichever implementation the process will use (SB3, which both build
    on, runs on torch; a checkpoint's implementation is known only once its
    run's configuration is read).
    """
    import torch

    torch.set_num_threads(1)
    flags = os.environ.get("XLA_FLAGS", "")
    if "xla_cpu_multi_thread_eigen" not in flags:
        os.environ["XLA_FLAGS"] = f"{flags} {_XLA_ONE_THREAD}".strip()


def _sac_class(name: str):
    check_algorithm(name)
    if name == "sac":
        from stable_baselines3 import SAC

        return SAC
    try:
        import sbx
    except ImportError:
        raise ValueError(
            "algorithm='sbx-sac' needs the SBX package: pip install 'lyapest[rl]' "
            "(or pip install sbx-rl)"
        ) from None
    return sbx.SAC


def make_agent(name: str, env, *, seed: int, **hyperparameters: Any):
    """A SAC agent on ``env`` with the given stable-baselines3 hyperparameters.

    Parameters
    ----------
    name : {"sac", "sbx-sac"}
    env : gymnasium.Env or VecEnv
    seed : int
    **hyperparameters
        Keywords of :class:`stable_baselines3.SAC` that both implementations
        share (``learning_rate``, ``gamma``, ``batch_size``, ``buffer_size``,
        ``learning_starts``, ``train_freq``, ``gradient_steps``, ``tau``,
        ``policy_kwargs``).

    Returns
    -------
    stable_baselines3.common.off_policy_algorithm.OffPolicyAlgorithm
    """
    cls = _sac_class(name)
    device = {"device": "cpu"} if name == "sac" else {}
    return cls("MlpPolicy", env, seed=seed, verbose=0, **device, **hyperparameters)


def load_agent(name: str, path):
    """Load a checkpoint saved by an agent of :func:`make_agent`.

    Parameters
    ----------
    name : {"sac", "sbx-sac"}
        The algorithm that saved it (a run's ``config.json`` says).
    path : str or PathLike
        A ``.zip`` checkpoint.
    """
    cls = _sac_class(name)
    return cls.load(path, device="cpu") if name == "sac" else cls.load(path)


def versions(name: str) -> dict[str, str]:
    """Versions of the libraries ``name`` trains with, for a run's ``result.json``."""
    import stable_baselines3
    import torch

    out = {"stable_baselines3": stable_baselines3.__version__, "torch": torch.__version__}
    if name == "sbx-sac":
        import jax
        import sbx

        out.update(sbx=sbx.__version__, jax=jax.__version__)
    return out
