"""Time integrators and the Newton solver they share."""
