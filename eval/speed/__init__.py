"""Speed measurements: environment steps per second against peer simulators (``throughput``,
``rllib_throughput``), seconds per P_cap cell (``cell_speed``), PPO samples per second of a
recipe (``train_speed``)."""
