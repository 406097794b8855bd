"""The reward cache builds its landscapes with the one builder, from any estimator."""

from __future__ import annotations

import numpy as np
import pytest

from lyapest import ModelEstimator, systems
from lyapest.datasets import record_exploration
from rl.landscape_cache import cached_dataset_landscape, cached_model_landscape

PEND = systems.get("pendulum", dt=0.1, substeps=10)


@pytest.fixture(scope="module")
def data():
    rng = np.random.default_rng(0)
    starts = np.column_stack([rng.uniform(-np.pi, np.pi, 40), rng.uniform(-8, 8, 40)])
    return record_exploration(PEND, starts, 50, max_action=1.25, seed=1)


def test_any_estimator_gives_a_cached_dataset_landscape(data, tmp_path):
    # The model as the "dataset" estimator: the same numbers as the model landscape.
    model = cached_model_landscape(PEND, 4, 11, cache_dir=tmp_path)
    via = cached_dataset_landscape(
        PEND, data, 4, 11, estimator=ModelEstimator(PEND, 4), cache_dir=tmp_path
    )
    np.testing.assert_array_equal(via.spectra, model.spectra)
    sample = cached_dataset_landscape(PEND, data, 4, 11, cache_dir=tmp_path)
    files = sorted(p.name for p in tmp_path.iterdir())
    assert len(files) == 3 and sum(name.startswith("pendulum-dataset-") for name in files) == 2
    # A second call reads the file instead of fitting again.
    again = cached_dataset_landscape(PEND, data, 4, 11, cache_dir=tmp_path)
    np.testing.assert_array_equal(again.spectra, sample.spectra)
    assert np.corrcoef(sample.suple.ravel(), model.suple.ravel())[0, 1] > 0.9


def test_estimator_and_its_parameters_are_not_both_given(data, tmp_path):
    with pytest.raises(ValueError, match="not both"):
        cached_dataset_landscape(
            PEND,
            data,
            4,
            11,
            estimator=ModelEstimator(PEND),
            estimator_params={"n_neighbors": 30},
            cache_dir=tmp_path,
        )
    with pytest.raises(ValueError, match="is not an estimator"):
        cached_dataset_landscape(PEND, data, 4, 11, estimator=PEND, cache_dir=tmp_path)


def test_dataset_landscapes_keep_the_rules_neighbour_count():
    """Not SampleLyapunov's default "auto": a landscape or refit is one fit (given: kept)."""
    from lyapest.landscape import data_estimator_params

    assert data_estimator_params(None, 10)["n_neighbors"] is None
    assert data_estimator_params({"n_neighbors": "auto"}, 10)["n_neighbors"] == "auto"
