"""Code shared by several FMUs: angle wrapping, the reduced-order model, ports, the FMI base."""
