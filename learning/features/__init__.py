"""SPANet-style context features (issue #7): a network trained supervised on the trial
dataset's per-trial labels, whose penultimate layer gives the bandits' contexts.

- :mod:`~learning.features.network`: :class:`FeatureConfig`, :class:`SPANet`, preprocessing
- :mod:`~learning.features.training`: masked smooth-L1 training, held-out split
- :mod:`~learning.features.extract`: contexts in eval mode, weights + metadata files
- :mod:`~learning.features.checks`: per-food mean baseline, ridge realisability
- :mod:`~learning.features.pipeline`: dataset -> contexts, checks, outputs (the CLI's work)
- :mod:`~learning.features.synthetic`: a tiny learnable image dataset for tests
- :mod:`~learning.features.files`: the metadata beside a weights file, a file's digest
  (imports no torch)
"""
