"""Iterative pantograph-catenary coupling of one time step (seed Section 3, steps 6-1 to 6-12).

Each step from t to t + dt. The pantograph is linear, so one trial of it at zero contact force
gives its head height z0 and compliance c, and under any force fc its head stands at
z0 + c fc (``head_response``). First, when the transport offers it, an impedance trial: the
catenary solves its step with the contact law of seed Eq. 18 built in,
fc = Ks max(z0 + c fc - z_wire, 0), which closes the step, usually in this one iteration.
Otherwise (or if the check fails), the fixed-point scheme of seed Section 3 accelerated by
Newton: guess fc (the last converged one), ask the catenary for a trial under it, compute the
penalty force from the head's and wire's trial heights and correct fc until the two agree. The
catenary reports its interface compliance (d height / d fc), so the correction is a Newton step
on

    r(fc) = fc - Ks max(z_head(fc) - z_wire(fc), 0),   dr/dfc = 1 + Ks (c_wire - c_head)

instead of a fixed-point sweep; a step usually converges in two trials. The step has converged
when the mismatch |r| / Ks [m] (the penetration implied by fc against the one computed) is at
most the scenario's ``coupling.tolerance``; the caller then commits both subsystems under the
converged force. The subsystems are reached through a transport (in-process calls or ROS 2
topics) with the methods used below; each call of the catenary is one exchange in the graph.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from .contact import penalty_force


class CouplingDivergence(RuntimeError):
    """The coupling iteration of a step did not converge; the message says when and why."""


class Transport(Protocol):
    # (z_head at zero contact force [m], d z_head / d fc [m/N]) for the step to t_next
    def head_response(self, t_next: float) -> tuple[float, float]: ...

    def catenary_trial(self, t_next: float, contact_force: float, x_contact: float
                       ) -> tuple[float, float]: ...  # (z_wire [m], d z_wire / d fc [m/N])

    # optional: (z_wire [m], d z_wire / d fc [m/N], fc [N]) with the contact law in the solve
    def catenary_trial_impedance(self, t_next: float, x_contact: float, z_head0: float,
                                 c_head: float, stiffness: float
                                 ) -> tuple[float, float, float]: ...


@dataclass(frozen=True)
class CouplingSettings:
    stiffness: float  # N/m, penalty Ks
    tolerance: float  # m
    max_iterations: int


@dataclass(frozen=True)
class StepResult:
    t: float
    x: float
    contact_force: float
    z_head: float
    z_wire: float
    iterations: int
    residual_m: float


def couple_step(link: Transport, s: CouplingSettings, t_next: float, x_contact: float,
                fc_guess: float) -> StepResult:
    """Converge the contact force of one step (the caller commits it)."""
    Ks = s.stiffness
    fc = max(fc_guess, 0.0)
    z0, c_head = link.head_response(t_next)
    first = 1
    if hasattr(link, "catenary_trial_impedance"):
        z_wire, _, fc = link.catenary_trial_impedance(t_next, x_contact, z0, c_head, Ks)
        z_head = z0 + c_head * fc
        r = fc - penalty_force(z_head, z_wire, Ks)
        if abs(r) / Ks <= s.tolerance:
            return StepResult(t_next, x_contact, fc, z_head, z_wire, 1, abs(r) / Ks)
        first = 2
    for k in range(first, s.max_iterations + 1):
        z_wire, c_wire = link.catenary_trial(t_next, fc, x_contact)
        z_head = z0 + c_head * fc
        f_pen = penalty_force(z_head, z_wire, Ks)
        r = fc - f_pen
        if abs(r) / Ks <= s.tolerance:
            return StepResult(t_next, x_contact, fc, z_head, z_wire, k, abs(r) / Ks)
        slope = 1.0 + Ks * (c_wire - c_head) if f_pen > 0.0 else 1.0
        fc = max(fc - r / slope, 0.0)
    raise CouplingDivergence(
        f"t = {t_next:.4f} s, x = {x_contact:.2f} m: pantograph-catenary coupling did not "
        f"converge in {s.max_iterations} iterations (penetration mismatch {abs(r) / Ks:.3e} m, "
        f"tolerance {s.tolerance:.1e} m)")
