"""Performance measurements (never timed assertions): `make bench` runs them all."""
