"""Modal reduction of elastic links (preprocessing outside the time loop, NumPy/SciPy only):
Craig–Bampton and free-interface bases, and the guidance for choosing and checking them.
See docs/reduction.md."""
from .craig_bampton import ReducedBasis, craig_bampton, free_interface
from .guidance import (APosteriori, Participation, a_posteriori, acceleration_load,
                       check_load, load_representation, modes_for_frequency, participation,
                       planar_positions, planar_rigid_directions, spatial_rigid_directions,
                       spin_load)

__all__ = ["ReducedBasis", "craig_bampton", "free_interface", "APosteriori", "Participation",
           "a_posteriori", "acceleration_load", "check_load", "load_representation",
           "modes_for_frequency", "participation", "planar_positions", "planar_rigid_directions",
           "spatial_rigid_directions", "spin_load"]
