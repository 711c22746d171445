"""Catalogue values -> model values, and the catalogue checks of a screw. Pure functions, SI.

The conventions (docs/machine.md has them with their sources):

- **Ball nut** (the ball-screw catalogues' rigidity table, e.g. THK, NSK, HIWIN): the listed
  axial rigidity K holds at a preload of 10 % of the dynamic load rating Ca; at another preload
  F_a0 it scales with the cube root of the preload (Hertzian contact), and the catalogues take
  80 % of it to allow for the nut's own deformation:

  .. math:: k_{nut} = f\\,K\\,\\left(\\frac{F_{a0}}{0.1\\,C_a}\\right)^{1/3},\\qquad f = 0.8

- **Screw diameters**: stiffness and bending use the root diameter d_r (the load-carrying core),
  the mass the mean of the nominal and root diameters (the threaded screw's metal, to a few %).
- **Support-bearing sets** of angular-contact rows (contact angle alpha, 60 deg for ball-screw
  support bearings): the catalogue lists the set's axial rigidity K_a for its arrangement (DB,
  DF, DT; DBD, DFD, DTD; DBB, DFF, DTT). Each of the n rows is a ring of Z balls, each a
  spring along its contact line at the angle psi_j around the axis; the row's axial rigidity
  is K_a / n, and summing its balls (the radial part of each is cot(alpha) times its axial
  part, and the mean of cos^2 psi_j is 1/2) gives its radial rigidity
  k_r = (K_a / n) cot^2(alpha) / 2, so the set's is K_r = K_a cot^2(alpha) / 2 (60 deg: K_a / 6).
  Every contact line of a row meets the axis at the row's load centre; with the load-centre
  spread a of the set (the distance between the outermost rows' load centres on the axis, from
  the catalogue drawing), the load centres sit evenly over a and the tilt rigidity about the
  set's centre is sum_i k_r x_i^2 (docs/machine.md derives both).
- **Guide blocks**: the catalogue's radial, reverse-radial and lateral rigidities per block; the
  normal (vertical) spring of the linear model is the mean of radial and reverse radial (a
  linear spring cannot differ up and down), the lateral one the lateral rigidity.
- **Critical speed** (catalogue formula, Euler-Bernoulli beam between the supports):
  n_c = 60 lambda^2 / (2 pi L^2) sqrt(E I / (rho A)) [1/min], lambda = 4.730 (fixed-fixed),
  3.927 (fixed-supported: the fixed-floating support), 1.875 (fixed-free), and a permissible
  speed of 0.8 n_c.
- **Buckling load**: P_k = eta pi^2 E I / L^2 with eta = 4 (fixed-fixed), 2 (fixed-supported),
  0.25 (fixed-free);
  the permissible load is the lower of 0.5 P_k and the yield limit P_2 = 116 d_r^2 [N], d_r in mm.
"""

from __future__ import annotations

import math

NUT_REFERENCE_PRELOAD = 0.1  # the catalogue rigidity is listed at a preload of 10 % of Ca
NUT_FACTOR = 0.8  # the catalogues' allowance for the nut's own deformation
ARRANGEMENT_ROWS = {"DB": 2, "DF": 2, "DT": 2, "DBD": 3, "DFD": 3, "DTD": 3, "DBB": 4, "DFF": 4, "DTT": 4}
SUPPORT_BEARING_ANGLE_RAD = math.radians(60.0)
CRITICAL_SPEED_LAMBDA = {"fixed-fixed": 4.730, "fixed-floating": 3.927, "fixed-free": 1.875}
CRITICAL_SPEED_SAFETY = 0.8
BUCKLING_ETA = {"fixed-fixed": 4.0, "fixed-floating": 2.0, "fixed-free": 0.25}
BUCKLING_SAFETY = 0.5


def nut_axial_stiffness(rigidity: float, preload: float, dynamic_load_rating: float,
                        factor: float = NUT_FACTOR) -> float:
    """[N/m] k = factor K (F_a0 / (0.1 Ca))^(1/3) from the catalogue rigidity K [N/m] at 10 % of
    the dynamic load rating Ca [N] and the preload F_a0 [N]."""
    return factor * rigidity * (preload / (NUT_REFERENCE_PRELOAD * dynamic_load_rating)) ** (1.0 / 3.0)


# Which way each row's contact lines meet the axis, row by row from the screw's end inward (the
# letters read from the set's end of the screw towards the nut; the far end's set is mounted
# mirrored): -1 towards the end, +1 away. Back-to-back (B, "O") rows lean outward, face-to-face (F, "X") inward, tandem (T)
# the same way; a 3- or 4-row set is a tandem group set against another as its letters say
# (DBD: a tandem pair back-to-back with one row).
ROW_FACING = {"DB": (-1, 1), "DF": (1, -1), "DT": (1, 1), "DBD": (-1, -1, 1), "DFD": (1, 1, -1),
              "DTD": (1, 1, 1), "DBB": (-1, -1, 1, 1), "DFF": (1, 1, -1, -1), "DTT": (1, 1, 1, 1)}


def load_centres(arrangement: str, contact_angle: float, spread: float | None = None,
                 row_width: float | None = None, pitch_radius: float | None = None) -> list[float] | None:
    """[m] each row's load centre on the axis, from the set's middle towards the nut: from the rows' width w and
    the balls' pitch radius R, row i at ``x_i = (i - (n - 1)/2) w`` and its centre at
    ``x_i + f_i R tan(alpha)`` (f_i its :data:`ROW_FACING`); else evenly over ``spread``; None
    without either."""
    rows = ARRANGEMENT_ROWS[arrangement]
    if row_width is not None and pitch_radius is not None:
        lever = pitch_radius * math.tan(contact_angle)
        return [(i - (rows - 1) / 2.0) * row_width + f * lever for i, f in enumerate(ROW_FACING[arrangement])]
    if spread is not None:
        return [spread * (i / (rows - 1) - 0.5) for i in range(rows)]
    return None


def bearing_set(axial: float, arrangement: str, contact_angle: float = SUPPORT_BEARING_ANGLE_RAD,
                spread: float | None = None, row_width: float | None = None,
                pitch_radius: float | None = None) -> tuple[float, float | None, float]:
    """(radial [N/m], tilt [N*m/rad] about the elastic centre or None without the rows'
    geometry, the elastic centre [m] from the set's middle) of a bearing set from its catalogue
    axial rigidity [N/m], arrangement, contact angle [rad], and its load-centre spread [m] or
    its rows' width and pitch radius [m] (:func:`load_centres`)."""
    rows = ARRANGEMENT_ROWS[arrangement]
    # a ring of balls: each ball's radial share is cot^2(alpha) times its axial one, along cos psi
    per_row_radial = axial / rows / math.tan(contact_angle) ** 2 / 2.0
    radial = rows * per_row_radial
    centres = load_centres(arrangement, contact_angle, spread, row_width, pitch_radius)
    if centres is None:
        return radial, None, 0.0
    middle = sum(centres) / rows  # the rows' radial springs are equal: their mean is the elastic centre
    return radial, per_row_radial * sum((x - middle) ** 2 for x in centres), middle


def guide_normal(radial: float, reverse_radial: float) -> float:
    """[N/m] the linear normal spring of a block: the mean of its radial and reverse-radial rigidity."""
    return 0.5 * (radial + reverse_radial)


def critical_speed_rpm(support: str, span: float, root_diameter: float, youngs_modulus: float,
                       density: float) -> float:
    """[1/min] the catalogue critical speed of a screw of ``span`` between its supports."""
    lam = CRITICAL_SPEED_LAMBDA[support]
    second_moment, area = math.pi * root_diameter**4 / 64.0, math.pi * root_diameter**2 / 4.0
    return 60.0 * lam**2 / (2.0 * math.pi * span**2) * math.sqrt(youngs_modulus * second_moment / (density * area))


def buckling_load(support: str, span: float, root_diameter: float, youngs_modulus: float) -> float:
    """[N] the Euler buckling load eta pi^2 E I / L^2 of the screw between its supports."""
    return BUCKLING_ETA[support] * math.pi**2 * youngs_modulus * math.pi * root_diameter**4 / 64.0 / span**2


def dn_speed_rpm(dn_limit: float, nominal_diameter: float) -> float:
    """[1/min] the speed the nut's circulation allows: the catalogue's DN limit d0 n [mm/min;
    here m/s] over the nominal diameter d0 [m]."""
    return dn_limit * 60.0 / nominal_diameter


def screw_limits(span: float, root_diameter: float, youngs_modulus: float, density: float,
                 supports: tuple[str, ...] = ("fixed-fixed", "fixed-floating", "fixed-free"),
                 dn_limit: float | None = None, nominal_diameter: float | None = None) -> list[dict[str, float | str]]:
    """The catalogue critical speed and buckling load for each support, with their safety
    factors applied, and the screw's yield limit: [{"support", "critical_speed_rpm",
    "permissible_speed_rpm", "speed_limit", "buckling_load_n", "yield_load_n",
    "permissible_load_n", "load_limit"}, ...] (and "dn_speed_rpm" with a DN limit [m/s] and the
    nominal diameter [m]). The permissible load is the lower of 0.5 P_k and the yield load, the
    permissible speed the lower of 0.8 n_c and the DN speed (``load_limit``, ``speed_limit``
    name which governs)."""
    out: list[dict[str, float | str]] = []
    p_y = yield_load(root_diameter)
    n_dn = dn_speed_rpm(dn_limit, nominal_diameter or root_diameter) if dn_limit is not None else None
    for support in supports:
        n_c = critical_speed_rpm(support, span, root_diameter, youngs_modulus, density)
        p_k = buckling_load(support, span, root_diameter, youngs_modulus)
        speed = CRITICAL_SPEED_SAFETY * n_c
        row: dict[str, float | str] = {"support": support, "critical_speed_rpm": n_c}
        if n_dn is not None:
            row["dn_speed_rpm"] = n_dn
        row["speed_limit"] = "DN" if n_dn is not None and n_dn < speed else "critical speed"
        out.append({**row, "permissible_speed_rpm": min(speed, n_dn) if n_dn is not None else speed,
                    "buckling_load_n": p_k, "yield_load_n": p_y,
                    "permissible_load_n": min(BUCKLING_SAFETY * p_k, p_y),
                    "load_limit": "buckling" if BUCKLING_SAFETY * p_k <= p_y else "yield"})
    return out


YIELD_LOAD_PER_MM2 = 116.0  # [N/mm^2] the catalogues' permissible tensile-compressive load P_2 = 116 d_r^2


def yield_load(root_diameter: float) -> float:
    """[N] the screw's permissible load from its yield stress, P_2 = 116 d_r^2 with d_r in mm
    (THK's formula; the screw shaft's allowable stress on its root section)."""
    return YIELD_LOAD_PER_MM2 * (root_diameter * 1e3) ** 2
