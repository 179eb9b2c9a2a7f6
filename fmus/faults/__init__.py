"""Generic signal fault injector FMU (sensor and actuator faults on a connection)."""
