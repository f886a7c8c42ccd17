"""``hrisafe iso``: ISO/TS 15066 Annex A limits per body region for the Gen3.

Example::

    hrisafe iso                       # every region of ISO/TS 15066, aligned table
    hrisafe iso --region chest --payload 0.5 --json
    hrisafe iso --table thesis_table_1 --effective-mass 4

For each region: the quasi-static and transient force limits, the spring constant, the human and
robot effective masses, the reduced mass, the largest permissible relative speed, the energy
limit and the tool-tip pressure check (see :mod:`hrisafe.analysis.iso15066`). The robot's m_R is
Annex A's M/2 + m_L unless ``--effective-mass`` is given; the Drake operational-space mass at the
flange along ``--direction`` (at the Home pose) and the speed it allows are shown beside it.
Exit code 0; 2 on bad input.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from hrisafe.errors import ParameterError, require_in_range, require_positive
from hrisafe.models.body_regions import DEFAULT_TABLE, TABLES, load_table, table_source

NAME = "iso"
HELP = "ISO/TS 15066 Annex A limits per body region"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    which = parser.add_mutually_exclusive_group()
    which.add_argument("--region", metavar="NAME", help="one body region of the table")
    which.add_argument("--all", action="store_true", help="every region of the table (the default)")
    parser.add_argument(
        "--table",
        default=DEFAULT_TABLE,
        metavar="NAME",
        help=f"body-region table: {', '.join(TABLES)} (default {DEFAULT_TABLE})",
    )
    parser.add_argument(
        "--payload",
        type=float,
        default=0.0,
        metavar="KG",
        help="payload m_L [kg], 0 to the arm's rated 4 kg (default 0)",  # test_help checks it
    )
    parser.add_argument(
        "--effective-mass",
        type=float,
        metavar="KG",
        help="robot effective mass m_R [kg] to use instead of Annex A's M/2 + m_L",
    )
    parser.add_argument(
        "--direction",
        default="0,1,0",
        metavar="X,Y,Z",
        help="world direction of the operational-space mass at the flange (default 0,1,0)",
    )
    parser.add_argument("--json", action="store_true", help="print a JSON list instead")


def parse_direction(text: str) -> np.ndarray:
    """``"x,y,z"`` as a unit 3-vector; raises :class:`ParameterError` naming ``--direction``."""
    # Drake's arm model loads when the command runs, not for --help
    from hrisafe.analysis import iso15066_limits

    parts = [p.strip() for p in str(text).split(",")]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise ParameterError(f"--direction must be three numbers x,y,z; got {text!r}") from None
    if len(values) != 3:
        raise ParameterError(f"--direction must be three numbers x,y,z; got {text!r}")
    try:
        return iso15066_limits.unit_direction(values)
    except ParameterError:
        raise ParameterError(
            f"--direction must be a non-zero finite vector; got {text!r}"
        ) from None


def run(args: argparse.Namespace) -> int:
    # Drake's arm model loads when the command runs, not for --help
    from hrisafe.analysis import iso15066_limits
    from hrisafe.models import gen3

    payload = float(
        require_in_range("--payload [kg]", args.payload, lower=0.0, upper=gen3.MAX_PAYLOAD)
    )
    if args.effective_mass is not None:
        require_positive("--effective-mass", args.effective_mass)
    u = parse_direction(args.direction)
    regions = load_table(args.table)  # raises UnknownNameError for a bad table
    m_u = iso15066_limits.operational_space_mass(u, payload=payload)
    kwargs = dict(table=args.table, effective_mass=args.effective_mass, operational_mass=m_u)
    if args.region is not None:
        limits = [iso15066_limits.region_limits(args.region, None, payload, u, **kwargs)]
    else:
        limits = [
            iso15066_limits.region_limits(r, None, payload, u, **kwargs) for r in regions.values()
        ]
    if args.json:
        print(json.dumps([lim.to_dict() for lim in limits], indent=2, allow_nan=False))
    else:
        print(format_table(limits, args.table, m_u, u, payload, args.effective_mass))
    return 0


def _num(value, fmt: str) -> str:
    return "-" if value is None else format(value, fmt)


def format_table(limits, table: str, m_u: float, u, payload: float, effective_mass) -> str:
    """The aligned text table of ``hrisafe iso``, with the robot mass and source above it."""
    # Drake's arm model loads when the command runs, not for --help
    from hrisafe.analysis import iso15066
    from hrisafe.models import gen3

    if effective_mass is not None:
        robot = f"m_R = {effective_mass:g} kg (given with --effective-mass)"
    else:
        m_r = iso15066.robot_effective_mass(gen3.MOVING_MASS, payload)
        robot = (
            f"m_R = M/2 + m_L = {gen3.MOVING_MASS:g}/2 + {payload:g} = {m_r:.4g} kg "
            "(Annex A; M = moving links of Kinova's GEN3_URDF_V12)"
        )
    u_txt = ", ".join(f"{x:.3g}" for x in u)
    lines = [
        f"ISO/TS 15066 Annex A limits per body region (table {table})",
        f"source: {table_source(table)}",
        f"robot:  {robot}",
        f"        m_u = {m_u:.4g} kg: Drake operational-space mass at the flange along "
        f"u = ({u_txt}) at HOME_Q, payload {payload:g} kg at the flange, incl. reflected "
        "rotor inertia (used for v_max(m_u) only)",
        f"tool:   sphere R = {gen3.TOOL_TIP_RADIUS:g} m; p = F / (pi d (2R - d)), d = F/k "
        "(ASSUMPTION: rigid sphere into linear tissue); p_lim is the most restrictive body area",
        "'-': transient contact not permitted (no transient limit in the table); "
        "'!': tool pressure at F_qs above p_lim",
        "",
    ]
    header = (
        "region",
        "F_qs [N]",
        "F_tr [N]",
        "k [N/mm]",
        "m_H [kg]",
        "m_R [kg]",
        "mu [kg]",
        "v_max [m/s]",
        "v_max(m_u) [m/s]",
        "E_max [J]",
        "p_lim [N/cm^2]",
        "p_tool@F_qs [N/cm^2]",
    )
    rows = []
    notes = []
    for lim in limits:
        rows.append(
            (
                lim.region,
                _num(lim.quasi_static_force_N, "g"),
                _num(lim.transient_force_N, "g"),
                _num(lim.spring_constant_N_per_m / 1000.0, "g"),
                _num(lim.effective_mass_kg, "g"),
                _num(lim.robot_effective_mass_kg, ".4g"),
                _num(lim.reduced_mass_kg, ".4g"),
                _num(lim.max_speed_m_s, ".3f"),
                _num(lim.operational_max_speed_m_s, ".3f"),
                _num(lim.energy_limit_J, ".3g"),
                f"{lim.quasi_static_pressure_limit_N_per_cm2:g} ({lim.pressure_body_area})",
                f"{lim.quasi_static_pressure_at_force_limit_N_per_cm2:.3g}"
                + ("" if lim.pressure_ok_at_quasi_static_force_limit else " !"),
            )
        )
        extra = [n for n in lim.note.split("; ") if n and "not permitted" not in n]
        if "ASSUMPTION" in lim.source:
            extra.append(lim.source[lim.source.index("ASSUMPTION") :].rstrip(")"))
        notes.extend(f"{lim.region}: {n}" for n in extra)
    widths = [max(len(r[i]) for r in (header, *rows)) for i in range(len(header))]

    left = {0, 10, 11}  # text columns; numbers are right-aligned

    def fmt(row):
        cells = zip(row, widths, strict=True)
        return "  ".join(
            c.ljust(w) if i in left else c.rjust(w) for i, (c, w) in enumerate(cells)
        ).rstrip()

    lines.append(fmt(header))
    lines.append("  ".join("-" * w for w in widths))
    lines.extend(fmt(r) for r in rows)
    if notes:
        lines.append("")
        lines.append("notes:")
        lines.extend(f"  {n}" for n in notes)
    return "\n".join(lines)
