"""plant FMU."""
