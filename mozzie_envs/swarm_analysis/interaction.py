"""Interacting pairs, the interaction graph and its subgroups, and Fig. 2.5's statistics (§2.2).

A pair is interacting at frame t when C_ij(t) > r* = 0.75 (§2.2.1: where the densities of the
model without interaction and of male–female couples cross). The instantaneous interaction
graph has an edge j → i (directed towards the follower) when i and j interact and m*_ij > 0
(i follows j); an interacting pair with m* = 0 follows neither way and gets both edges (our
reading: §2.2 does not say). A subgroup is a weakly connected component of the graph
(§2.2.2), so it depends on the interacting pairs only, not on the directions.

Every function takes the (N, N, T) correlation and lag arrays of
:func:`~mozzie_envs.swarm_analysis.correlation.correlation_matrix` (NaN: not interacting).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

__all__ = ["R_STAR", "interacting", "interaction_graph", "subgroups", "subgroup_sizes",
           "size_distribution", "randomized_edges", "interaction_durations",
           "neighbour_rank_of_partner", "pair_distances", "SubgroupRegression",
           "subgroups_against_swarm_size"]

#: §2.2.1: the correlation threshold above which a pair is interacting.
R_STAR = 0.75


def interacting(correlation: np.ndarray, threshold: float = R_STAR) -> np.ndarray:
    """(N, N, T) bool: C_ij(t) > threshold (NaN: False)."""
    with np.errstate(invalid="ignore"):
        return np.nan_to_num(correlation, nan=-np.inf) > threshold


def interaction_graph(correlation: np.ndarray, lag: np.ndarray, threshold: float = R_STAR
                      ) -> np.ndarray:
    """(N, N, T) bool adjacency, entry [j, i, t] for the edge j → i (i follows j at frame t):
    interacting with m*_ij > 0, or interacting with m* = 0 (both edges)."""
    pairs = interacting(correlation, threshold)
    follows = pairs & (lag >= 0)  # [i, j]: i follows j (or neither leads)
    return np.swapaxes(follows, 0, 1)


def subgroups(adjacency: np.ndarray) -> np.ndarray:
    """(N, T) int: the label of each agent's weakly connected component at each frame (labels
    0, 1, … per frame; an agent without an edge is a component of its own)."""
    n, _, frames = adjacency.shape
    labels = np.empty((n, frames), int)
    for t in range(frames):  # one sparse graph per frame; scipy labels its components
        _, labels[:, t] = connected_components(csr_matrix(adjacency[:, :, t]), directed=True,
                                               connection="weak")
    return labels


def subgroup_sizes(labels: np.ndarray, present: np.ndarray | None = None) -> np.ndarray:
    """(N, T) int: the size of the subgroup each agent belongs to (0 where absent)."""
    n, frames = labels.shape
    present = np.ones_like(labels, bool) if present is None else present
    sizes = np.zeros((n, frames), int)
    for t in range(frames):
        counts = np.bincount(labels[present[:, t], t], minlength=n)
        sizes[:, t] = np.where(present[:, t], counts[labels[:, t]], 0)
    return sizes


def size_distribution(sizes: np.ndarray, smallest: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Fig. 2.5-d: (size, probability) of the subgroup an agent is in, over agent-frames in
    subgroups of at least ``smallest`` (size 1 is no interaction)."""
    sizes = np.asarray(sizes)
    kept = sizes[sizes >= smallest]
    if kept.size == 0:
        return np.array([], int), np.array([])
    counts = np.bincount(kept)
    values = np.flatnonzero(counts)
    return values, counts[values] / kept.size


def randomized_edges(adjacency: np.ndarray, present: np.ndarray, rng: np.random.Generator
                     ) -> np.ndarray:
    """Fig. 2.5-d's null model: at each frame the same number of interacting pairs as in
    ``adjacency``, placed uniformly at random among the pairs of agents present then
    (undirected, symmetric adjacency)."""
    n, _, frames = adjacency.shape
    undirected = adjacency | np.swapaxes(adjacency, 0, 1)
    upper_i, upper_j = np.triu_indices(n, 1)
    out = np.zeros_like(adjacency)
    for t in range(frames):
        edges = int(undirected[upper_i, upper_j, t].sum())
        here = present[upper_i, t] & present[upper_j, t]
        candidates = np.flatnonzero(here)
        if edges == 0 or len(candidates) == 0:
            continue
        chosen = rng.choice(candidates, size=min(edges, len(candidates)), replace=False)
        out[upper_i[chosen], upper_j[chosen], t] = True
        out[upper_j[chosen], upper_i[chosen], t] = True
    return out


def interaction_durations(correlation: np.ndarray, dt: float, threshold: float = R_STAR
                          ) -> np.ndarray:
    """Fig. 2.5-c: the length (s) of every run of consecutive frames in which a pair (i < j)
    stays above the threshold; runs cut by the record's ends are included."""
    pairs = interacting(correlation, threshold)
    i, j = np.triu_indices(pairs.shape[0], 1)
    runs = pairs[i, j].astype(np.int8)  # (pairs, T)
    padded = np.pad(runs, ((0, 0), (1, 1)))
    edges = np.diff(padded, axis=1)
    starts = np.nonzero(edges == 1)
    ends = np.nonzero(edges == -1)
    return (ends[1] - starts[1]) * float(dt)  # row-major order: starts and ends pair up


def pair_distances(positions: np.ndarray) -> np.ndarray:
    """(N, N, T) distances between agents (NaN where either is absent)."""
    diff = positions[:, None] - positions[None, :]
    return np.linalg.norm(diff, axis=-1)


def neighbour_rank_of_partner(correlation: np.ndarray, distances: np.ndarray,
                              threshold: float = R_STAR) -> np.ndarray:
    """Fig. 2.5-b: for each agent and frame where it interacts, the distance rank (1: nearest)
    of the partner with the greatest correlation, among the agents present then; a flat array
    of ranks (histogram it, normalised, for the probability of interacting with the k-th
    neighbour)."""
    pairs = interacting(correlation, threshold)
    n = correlation.shape[0]
    score = np.where(pairs, correlation, -np.inf)
    partner = np.argmax(score, axis=1)  # (N, T)
    has = pairs.any(axis=1)
    d = np.where(np.eye(n, dtype=bool)[:, :, None], np.nan, distances)
    d_partner = np.take_along_axis(d, partner[:, None], axis=1)[:, 0]
    with np.errstate(invalid="ignore"):
        closer = (d < d_partner[:, None]).sum(axis=1)  # NaN distances never count
    return (closer + 1)[has]


@dataclass(frozen=True)
class SubgroupRegression:
    """Fig. 2.5-e: the number of subgroups (size ≥ 2) against the swarm size, per frame, with
    the least-squares line through the origin and its R² (1 − SS_res / SS_tot about the mean)."""

    swarm_size: np.ndarray
    n_subgroups: np.ndarray
    slope: float
    r_squared: float


def subgroups_against_swarm_size(labels: np.ndarray, present: np.ndarray
                                 ) -> SubgroupRegression:
    """Per frame, the agents present and the subgroups of two or more; the line through O."""
    sizes = subgroup_sizes(labels, present)
    swarm = present.sum(axis=0).astype(float)
    groups = np.array([len(np.unique(labels[(sizes[:, t] >= 2), t]))
                       for t in range(labels.shape[1])], float)
    denominator = float(swarm @ swarm)
    slope = float(swarm @ groups) / denominator if denominator else float("nan")
    residual = groups - slope * swarm
    total = float(((groups - groups.mean()) ** 2).sum())
    r2 = 1.0 - float(residual @ residual) / total if total else float("nan")
    return SubgroupRegression(swarm, groups, slope, r2)
