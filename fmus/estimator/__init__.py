"""estimator FMU."""
