"""Plumbing shared by the benchmark, the figures and the speed measurements: atomic result
writers (``io``), the batched P_cap sweeps and their executors (``sweep``, ``ray_backend``), the
batched pursuit rollout (``rollout``) and the optional extras' checks (``extras``)."""
