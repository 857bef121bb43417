"""The labelled trial dataset D: grid, storage (Parquet + npz image shards) and generation.

See docs/dataset.md for the on-disk layout. ``load_dataset(DIR)`` opens a dataset;
``generate_dataset(DIR, grid)`` makes (or resumes) one.
"""

from manipulation.dataset.grid import DatasetGrid, TrialKey, trial_seed
from manipulation.dataset.store import Dataset, load_dataset

__all__ = ["Dataset", "DatasetGrid", "TrialKey", "load_dataset", "trial_seed"]
