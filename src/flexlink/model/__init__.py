"""Compiled numerical models: static topology + traced parameter arrays."""
from .compile import compile_mechanism
from .model import Model, Topology

__all__ = ["Model", "Topology", "compile_mechanism"]
