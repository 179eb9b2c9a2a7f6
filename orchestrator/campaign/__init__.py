"""Monte Carlo and grid campaigns over scenario parameters, run on dask.distributed.

    seasquirt campaign SPEC [--scheduler ADDRESS] [--workers N] [--resume] [--out DIR]
                            [--limit N] [--run-timeout S]

A campaign goes through the package's parts in this order:

- :mod:`.spec`: the campaign TOML, loaded and every key checked (:class:`CampaignSpec`);
- :mod:`.plan`: every run of it with its parameter draws and seed (:func:`plan_runs`,
  :func:`scenario_for`);
- :mod:`.runner`: the runs as dask tasks, the table they fill, resuming it
  (:func:`run_campaign`);
- :mod:`.task`: one run as a dask task, its row (:func:`run_task`), flown in
  :mod:`.isolation`'s child process (:mod:`.child`) under a wall-clock limit;
- :mod:`.report`: each run's row of metrics and the campaign's summary figure
  (:func:`run_metrics`, :func:`plot_summary`);
- :mod:`.command`: ``seasquirt campaign``.

Every name those modules export is importable from here too, where it was
before campaign.py was split into them.
"""

from .command import cmd_campaign, register
from .plan import HYDRODYNAMIC_PREFIXES, NOT_HYDRODYNAMIC, derived_seed, plan_runs, scenario_for
from .isolation import DEFAULT_RUN_TIMEOUT
from .report import HASH_PREFIX, METRIC_COLUMNS, plot_summary, run_metrics, safety_net_limits
from .runner import (PLOT_FILE, ROWS_FILE, SPEC_FILE, ProgressBar, read_rows, run_campaign,
                     run_task, start_client)
from .spec import (ALL_COEFFICIENTS, COEFFICIENT_COMPONENT_KEY, DISTRIBUTIONS, METHODS,
                   SPEC_KEYS, CampaignError, CampaignSpec, Distribution, builtin_campaigns,
                   campaign_from_data, load_campaign)

__all__ = ["CampaignSpec", "CampaignError", "Distribution", "load_campaign", "campaign_from_data",
           "builtin_campaigns", "plan_runs", "scenario_for", "derived_seed", "run_task",
           "run_campaign", "start_client", "read_rows", "ProgressBar", "run_metrics",
           "safety_net_limits", "plot_summary", "METRIC_COLUMNS", "cmd_campaign", "register",
           "SPEC_KEYS", "DISTRIBUTIONS", "METHODS", "COEFFICIENT_COMPONENT_KEY",
           "ALL_COEFFICIENTS", "HYDRODYNAMIC_PREFIXES", "NOT_HYDRODYNAMIC", "ROWS_FILE",
           "SPEC_FILE", "PLOT_FILE", "DEFAULT_RUN_TIMEOUT", "HASH_PREFIX"]
