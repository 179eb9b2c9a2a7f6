"""controller FMU."""
