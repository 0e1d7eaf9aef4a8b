"""The swarm-analysis toolkit of Chapters 2–3, usable on any trajectories.

Input: :class:`Trajectories` (positions and velocities, N agents × T frames × 2 or 3 dimensions,
at a frame interval) from a mozzie rollout, the mosquito models or a user's tracking data
(NumPy arrays, or the CSV layout of :func:`read_csv`).

* :mod:`.correlation`: the unit-velocity cross correlation (2.2), the pair correlation C_ij(t) and
  its optimal lag m* (2.3)–(2.4) with §2.1's window, lag bound, local-maximum rule and m* = 0
  fallback;
* :mod:`.interaction`: interacting pairs (r* = 0.75), the interaction graph directed towards the
  followers, its weakly connected subgroups, and Fig. 2.5's statistics with the randomised-edges
  null model;
* :mod:`.coupling`: the pursuit metrics Λ_MP, Λ_FP, Λ_MC (3.1), the delayed spring–damper fit
  (3.3) with lag selection, and the delay margin τ*(k, b) of (3.4).
"""

from mozzie_envs.swarm_analysis.correlation import (
    M_MAX,
    T_W,
    correlation_matrix,
    lagged_correlations,
    optimal_lag,
    pair_correlation,
    pair_values,
    unit_velocity_cross_correlation,
)
from mozzie_envs.swarm_analysis.coupling import (
    CouplingFit,
    PursuitMetrics,
    close_encounter_frame,
    delay_margin,
    fit_coupling,
    fitted_acceleration,
    pursuit_metrics,
)
from mozzie_envs.swarm_analysis.interaction import (
    R_STAR,
    SubgroupRegression,
    interacting,
    interaction_durations,
    interaction_graph,
    neighbour_rank_of_partner,
    pair_distances,
    randomized_edges,
    size_distribution,
    subgroup_sizes,
    subgroups,
    subgroups_against_swarm_size,
)
from mozzie_envs.swarm_analysis.trajectories import (
    Trajectories,
    central_difference,
    csv_text,
    read_csv,
    unit_vectors,
    write_csv,
)

__all__ = [
    "M_MAX", "R_STAR", "T_W", "CouplingFit", "PursuitMetrics", "SubgroupRegression",
    "Trajectories", "central_difference", "close_encounter_frame", "correlation_matrix",
    "csv_text", "delay_margin", "fit_coupling", "fitted_acceleration", "interacting",
    "interaction_durations", "interaction_graph", "lagged_correlations",
    "neighbour_rank_of_partner", "optimal_lag", "pair_correlation", "pair_distances",
    "pair_values",
    "pursuit_metrics", "randomized_edges", "read_csv", "size_distribution", "subgroup_sizes",
    "subgroups", "subgroups_against_swarm_size", "unit_vectors",
    "unit_velocity_cross_correlation", "write_csv",
]
