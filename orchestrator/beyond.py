"""`seasquirt beyond`, where the CLI finds it: the study is :mod:`seasquirt.studies.beyond`."""

from .studies.beyond import lag_overrides, register, run_beyond

__all__ = ["register", "run_beyond", "lag_overrides"]
