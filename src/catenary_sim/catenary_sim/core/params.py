"""Parameters of a simple (stitchless) overhead contact line.

SI units throughout. The line has ``n_spans`` equal spans of ``span_length``; supports sit at
``x_k = k * span_length`` for ``k = 0 .. n_spans``. In every span the droppers hang at the same
``positions`` measured from the span's first support, and the contact wire is pre-sagged by
``presag[j]`` (downward) at dropper ``j``.

Derived quantities used by the physics:

- line length ``L_line = n_spans * span_length`` [m];
- transverse wave speed of the contact wire ``c = sqrt(T / rho)`` [m/s], with ``T`` the design
  tension and ``rho`` the mass per length (the speed ratio ``v / c`` governs the dynamic
  amplification of the line).

All dataclasses are frozen and validated on construction; a ``ValueError`` names the field
first, then says what is valid and the value received, e.g.
``"tension: must be > 0 N, got -5.0"``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


def _check_number(field: str, value: object, unit: str, *, low: float = 0.0,
                  inclusive: bool) -> None:
    # bool is an int subclass; a True tension is a mistake, never a number.
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{field}: must be a finite number in {unit}, got {value!r}")
    if value < low or (value == low and not inclusive):
        op = ">=" if inclusive else ">"
        raise ValueError(f"{field}: must be {op} {low:g} {unit}, got {value!r}")


def _as_float_tuple(field: str, values: object) -> tuple[float, ...]:
    if isinstance(values, (str, bytes)) or not hasattr(values, "__iter__"):
        raise ValueError(f"{field}: must be a sequence of numbers, got {values!r}")
    values = tuple(values)
    for v in values:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ValueError(f"{field}: must contain finite numbers only, got {values!r}")
    return tuple(float(v) for v in values)


@dataclass(frozen=True)
class WireParams:
    """One cable (contact wire or messenger)."""

    mass_per_length: float  # kg/m, > 0
    tension: float  # N, > 0 (design horizontal tension)
    EA: float  # N, > 0 (axial stiffness)
    EI: float  # N m^2, >= 0 (bending stiffness)
    element_length: float  # m, > 0 (target element size: unstrained element lengths are <= this)

    def __post_init__(self) -> None:
        _check_number("mass_per_length", self.mass_per_length, "kg/m", inclusive=False)
        _check_number("tension", self.tension, "N", inclusive=False)
        _check_number("EA", self.EA, "N", inclusive=False)
        _check_number("EI", self.EI, "N m^2", inclusive=True)
        _check_number("element_length", self.element_length, "m", inclusive=False)


@dataclass(frozen=True)
class DropperParams:
    """The droppers of one span (the same layout in every span).

    ``positions`` are checked against the span length by :class:`CatenaryParams`.
    """

    positions: tuple[float, ...]  # m from the span's first support
    stiffness: float | None  # N/m in tension (exactly one of stiffness / EA is given)
    EA: float | None  # N (stiffness = EA / length)
    mass_per_length: float  # kg/m, >= 0
    clamp_mass_messenger: float  # kg, >= 0
    clamp_mass_contact_wire: float  # kg, >= 0

    def __post_init__(self) -> None:
        # Lists are accepted for convenience; stored as a tuple so the object stays immutable.
        object.__setattr__(self, "positions", _as_float_tuple("positions", self.positions))
        if not self.positions:
            raise ValueError(f"positions: must list at least one dropper, got {self.positions!r}")
        if (self.stiffness is None) == (self.EA is None):
            raise ValueError(
                "stiffness: give exactly one of stiffness (N/m) or EA (N), "
                f"got stiffness={self.stiffness!r}, EA={self.EA!r}")
        if self.stiffness is not None:
            _check_number("stiffness", self.stiffness, "N/m", inclusive=False)
        if self.EA is not None:
            _check_number("EA", self.EA, "N", inclusive=False)
        _check_number("mass_per_length", self.mass_per_length, "kg/m", inclusive=True)
        _check_number("clamp_mass_messenger", self.clamp_mass_messenger, "kg", inclusive=True)
        _check_number("clamp_mass_contact_wire", self.clamp_mass_contact_wire, "kg",
                      inclusive=True)


LATERAL_DOFS = ("held", "free")


@dataclass(frozen=True)
class CatenaryParams:
    """A simple catenary of ``n_spans`` identical spans."""

    n_spans: int  # >= 1
    span_length: float  # m, > 0
    contact_wire_height: float  # m, > 0 (design height at supports)
    encumbrance: float  # m, > 0 (messenger above contact wire at the supports)
    stagger: float  # m, >= 0 (contact wire at +stagger/-stagger alternately at supports)
    contact_wire: WireParams
    messenger: WireParams
    droppers: DropperParams
    presag: tuple[float, ...]  # m, downward pre-sag at each dropper, 0 <= p < encumbrance
    steady_arm_mass: float  # kg, >= 0
    steady_arm_stiffness: float  # N/m, >= 0 (vertical, contact wire at each support)
    messenger_support_stiffness: float  # N/m, > 0 (vertical, messenger at each support)
    rayleigh_alpha: float  # 1/s, >= 0   (C = alpha M + beta K)
    rayleigh_beta: float  # s, >= 0
    # "held": the wires' lateral DOFs stay at the installed plan (the vertical model, two
    # thirds of the unknowns); "free": they are solved too (all three coordinates of a node)
    lateral_dofs: str = "held"

    def __post_init__(self) -> None:
        if self.lateral_dofs not in LATERAL_DOFS:
            raise ValueError(f"lateral_dofs: must be one of {', '.join(LATERAL_DOFS)}, "
                             f"got {self.lateral_dofs!r}")
        if isinstance(self.n_spans, bool) or not isinstance(self.n_spans, int) or self.n_spans < 1:
            raise ValueError(f"n_spans: must be an integer >= 1, got {self.n_spans!r}")
        _check_number("span_length", self.span_length, "m", inclusive=False)
        _check_number("contact_wire_height", self.contact_wire_height, "m", inclusive=False)
        _check_number("encumbrance", self.encumbrance, "m", inclusive=False)
        _check_number("stagger", self.stagger, "m", inclusive=True)
        for field, cls in (("contact_wire", WireParams), ("messenger", WireParams),
                           ("droppers", DropperParams)):
            if not isinstance(getattr(self, field), cls):
                raise ValueError(f"{field}: must be a {cls.__name__}, "
                                 f"got {getattr(self, field)!r}")

        x = self.droppers.positions
        if any(b <= a for a, b in zip(x, x[1:])) or x[0] <= 0.0 or x[-1] >= self.span_length:
            raise ValueError(
                "droppers.positions: must be strictly increasing and inside "
                f"(0, span_length = {self.span_length:g}) m, got {x!r}")

        object.__setattr__(self, "presag", _as_float_tuple("presag", self.presag))
        if len(self.presag) != len(x):
            raise ValueError(f"presag: must give one value per dropper ({len(x)}), "
                             f"got {len(self.presag)}: {self.presag!r}")
        if any(p < 0.0 or p >= self.encumbrance for p in self.presag):
            raise ValueError(
                f"presag: each must be >= 0 and < encumbrance = {self.encumbrance:g} m, "
                f"got {self.presag!r}")

        _check_number("steady_arm_mass", self.steady_arm_mass, "kg", inclusive=True)
        _check_number("steady_arm_stiffness", self.steady_arm_stiffness, "N/m", inclusive=True)
        _check_number("messenger_support_stiffness", self.messenger_support_stiffness, "N/m",
                      inclusive=False)
        _check_number("rayleigh_alpha", self.rayleigh_alpha, "1/s", inclusive=True)
        _check_number("rayleigh_beta", self.rayleigh_beta, "s", inclusive=True)

    @property
    def line_length(self) -> float:
        """Length of the line from the first to the last support, m."""
        return self.n_spans * self.span_length

    @property
    def wave_speed(self) -> float:
        """Transverse wave speed of the contact wire, c = sqrt(T / rho), m/s."""
        return math.sqrt(self.contact_wire.tension / self.contact_wire.mass_per_length)

    @property
    def support_positions(self) -> tuple[float, ...]:
        """x of every support, n_spans + 1 values, m."""
        return tuple(k * self.span_length for k in range(self.n_spans + 1))
