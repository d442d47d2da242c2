"""mi20: a collision-aware state estimator for identical robot-soccer robots (MI20, MiroSoT).

The package itself is the pure core: geometry, collisions, filters, tracking. It opens no
socket or serial port and never reads the clock.
"""

__version__ = "0.1.0"
