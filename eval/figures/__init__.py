"""The dissertation's figures and tables re-made with the project (Table 4.2, Figs. 4.6–4.7,
5.3, 5.7, 5.9, 5.11, the §6.2.3 payoff matrix, Figs. 2.3/2.7, the §3.5 claim), and the fidelity
report that checks each claim (``fidelity``; its rows ``fidelity_pursuit``,
``fidelity_guardians``, ``fidelity_checks``; their machinery ``fidelity_core``)."""
