"""The benchmark: evaluate a policy under a task's protocol (``evaluate``), load policies by name
(``policies``), tune the scripted baselines (``tune``, its search spaces ``tune_space``),
summarise learned results over training seeds (``seeds``), the report and the README's generated
sections (``report``, ``readme``), recorded episodes (``record``) and two checks of the tasks'
design (``reward_ranking``, ``decision_interval``)."""
