"""A bounded force controller for an active pantograph (the example of the open pantograph
interface, ``vehicle_track_sim.active_pantograph_node``).

Each step k the controller reads the contact force fc_k measured in that step, low-passes it
and commands the actuator force for the next step:

    y_k   = y_{k-1} + a (fc_k - y_{k-1}),        a = 1 - exp(-2 pi f_c dt)   (first order)
    F_k+1 = clip(g (F_ref - y_k), -F_max, F_max)                              [N, up +]

with y_0 = F_ref. A contact force below the reference lifts the mass the actuator acts on,
one above it lowers it; the gain g is dimensionless (N of actuator force per N of force
error). The one-step delay is the measurement's: the step's force is known only once the step
has converged, so within a step the pantograph stays linear in the contact force, as the
interface asks (``contact_coupler.graph.pantograph_interface``). Gain 0 commands nothing.
"""

from __future__ import annotations

import math


class ForceController:
    """Proportional control of the low-passed contact force, bounded (module docstring)."""

    def __init__(self, reference_N: float, gain: float, limit_N: float, filter_hz: float,
                 dt: float):
        for name, value, ok in (("gain", gain, gain >= 0.0), ("limit_N", limit_N, limit_N >= 0.0),
                                ("filter_hz", filter_hz, filter_hz > 0.0), ("dt", dt, dt > 0.0)):
            if not (math.isfinite(value) and ok):
                raise ValueError(f"{name}: must be a finite number "
                                 f"{'> 0' if name in ('filter_hz', 'dt') else '>= 0'}, "
                                 f"got {value!r}")
        self.reference, self.gain, self.limit = float(reference_N), float(gain), float(limit_N)
        self.alpha = 1.0 - math.exp(-2.0 * math.pi * filter_hz * dt)
        self.filtered = self.reference
        self.force = 0.0  # the command for the next step [N]

    def update(self, measured_N: float) -> float:
        """The actuator force for the next step from the force measured in this one."""
        self.filtered += self.alpha * (measured_N - self.filtered)
        f = self.gain * (self.reference - self.filtered)
        self.force = min(max(f, -self.limit), self.limit)
        return self.force
