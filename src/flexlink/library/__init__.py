"""Reference mechanisms as builders (each returns a `Mechanism`; all parameters settable)."""
from .basic import cantilever, double_pendulum, pendulum, spinning_beam
from .spin_up_beam import spin_up_beam

__all__ = ["cantilever", "double_pendulum", "pendulum", "spin_up_beam", "spinning_beam"]
