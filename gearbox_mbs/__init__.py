"""gearbox-mbs: vibration of a two-stage helical wind-turbine gearbox with non-uniform wear, on Exudyn."""

__version__ = "0.1.0"
