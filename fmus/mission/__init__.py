"""mission FMU."""
