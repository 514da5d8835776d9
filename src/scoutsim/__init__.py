"""SCOUt: a platform for modelling, simulating and controlling exploration robots."""

__version__ = "0.1.0"
