"""Reference mechanisms as builders (each returns a `Mechanism`; all parameters settable)."""
from .basic import cantilever, double_pendulum, pendulum, spinning_beam, very_flexible_pendulum
from .four_bar import crank_rocker, four_bar, freudenstein_output
from .slider_crank import midpoint_deflection_over_length, rigid_slider_position, slider_crank
from .spin_up_beam import spin_up_beam

__all__ = ["cantilever", "crank_rocker", "double_pendulum", "four_bar", "freudenstein_output",
           "midpoint_deflection_over_length", "pendulum", "rigid_slider_position",
           "slider_crank", "spin_up_beam", "spinning_beam", "very_flexible_pendulum"]
