"""seasquirt-fmi: the orchestrator, scenarios, metrics, plots and CLI."""
__version__ = "0.1.0"
