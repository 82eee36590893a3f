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

import numpy as np

from .contact import penalty_force


class CouplingDivergence(RuntimeError):
    """The coupling iteration of a step did not converge; the message says when and why."""


class Transport(Protocol):
    """Every quantity is one per pantograph ((n_c,) arrays, the leading pantograph first)."""

    # (z_head at zero contact force [m], d z_head / d fc [m/N]) for the step to t_next
    def head_response(self, t_next: float) -> tuple[np.ndarray, np.ndarray]: ...

    # (z_wire [m], d z_wire_i / d fc_j [m/N] (n_c, n_c))
    def catenary_trial(self, t_next: float, contact_force: np.ndarray, x_contact: np.ndarray
                       ) -> tuple[np.ndarray, np.ndarray]: ...

    # optional: (z_wire [m], d z_wire / d fc, fc [N]) with the contact laws in the solve
    def catenary_trial_impedance(self, t_next: float, x_contact: np.ndarray,
                                 z_head0: np.ndarray, c_head: np.ndarray, stiffness: float
                                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...


@dataclass(frozen=True)
class CouplingSettings:
    stiffness: float  # N/m, penalty Ks
    tolerance: float  # m
    max_iterations: int
    # False: a step closes with the impedance trial whatever its mismatch (a pantograph that
    # answers once per step; the mismatch is reported, not iterated away)
    iterate: bool = True


@dataclass(frozen=True)
class StepResult:
    """The converged step; contact_force, z_head, z_wire and x one per pantograph."""

    t: float
    x: np.ndarray
    contact_force: np.ndarray
    z_head: np.ndarray
    z_wire: np.ndarray
    iterations: int
    residual_m: float  # the largest of the pantographs' penetration mismatches


def _penalty(z_head: np.ndarray, z_wire: np.ndarray, Ks: float) -> np.ndarray:
    return np.array([penalty_force(h, w, Ks) for h, w in zip(z_head, z_wire)])


def couple_step(link: Transport, s: CouplingSettings, t_next: float, x_contact: np.ndarray,
                fc_guess: np.ndarray) -> StepResult:
    """Converge the contact forces of one step (the caller commits them)."""
    Ks = s.stiffness
    fc = np.maximum(fc_guess, 0.0)
    z0, c_head = link.head_response(t_next)
    first = 1
    if hasattr(link, "catenary_trial_impedance"):
        z_wire, _, fc = link.catenary_trial_impedance(t_next, x_contact, z0, c_head, Ks)
        z_head = z0 + c_head * fc
        worst = np.max(np.abs(fc - _penalty(z_head, z_wire, Ks)))
        if worst / Ks <= s.tolerance or not s.iterate:
            return StepResult(t_next, x_contact, fc, z_head, z_wire, 1, worst / Ks)
        first = 2
    for k in range(first, s.max_iterations + 1):
        z_wire, c_wire = link.catenary_trial(t_next, fc, x_contact)
        z_head = z0 + c_head * fc
        f_pen = _penalty(z_head, z_wire, Ks)
        r = fc - f_pen
        worst = np.max(np.abs(r))
        if worst / Ks <= s.tolerance:
            return StepResult(t_next, x_contact, fc, z_head, z_wire, k, worst / Ks)
        # Newton on r(fc): dr_i/dfc_j = delta_ij + Ks (c_wire_ij - c_head_i delta_ij) where
        # pantograph i touches, delta_ij where it has lost contact
        slope = np.where((f_pen > 0.0)[:, None],
                         np.eye(fc.size) + Ks * (c_wire - np.diag(c_head)), np.eye(fc.size))
        step = r / slope[0, 0] if fc.size == 1 else np.linalg.solve(slope, r)
        fc = np.maximum(fc - step, 0.0)
    raise CouplingDivergence(
        f"t = {t_next:.4f} s, x = {_where(x_contact)}: pantograph-catenary coupling did not "
        f"converge in {s.max_iterations} iterations (penetration mismatch {worst / Ks:.3e} m, "
        f"tolerance {s.tolerance:.1e} m)")


def _where(x_contact: np.ndarray) -> str:
    """The pantographs' positions for a message: "12.34 m" or "12.34, -187.66 m"."""
    return ", ".join(f"{x:.2f}" for x in x_contact) + " m"
