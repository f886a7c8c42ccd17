"""Body regions and their biomechanical limits, loaded from ``body_regions.yaml``.

Two published tables are held, never merged (see the YAML's header for every column's source):

* ``iso_ts_15066``: ISO/TS 15066:2016 Annex A, Tables A.2 (forces, pressures) and A.3 (effective
  spring constants and masses). The default.
* ``thesis_table_1``: the thesis's Table 1 (IFA/BGIA body model): CSF, IMF, PSP, CC. It has no
  effective masses; each region takes m_H from a named ISO/TS 15066 region (Table A.3), and its
  ``source`` says which.

All values in :class:`BodyRegion` are SI except pressures, which stay in N/cm^2 as both tables
print them (the unit is in every name that carries one).

Names: each body part has one canonical name in both tables (``hand_fingers``, ``abdomen``,
``neck``, ...); a row's ``aliases`` (the other table's name for the part, e.g. ``hand_finger``,
``belly``, or a finer part the row covers, e.g. ``neck_front_larynx`` in ISO/TS 15066's one neck
row) select it too. :func:`canonical_name` resolves a name; records carry the canonical one.

Example:
    >>> from hrisafe.models.body_regions import load_region
    >>> load_region("neck").spring_constant  # [N/m]
    50000.0
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from hrisafe.errors import ConfigError, UnknownNameError

#: The tables this module knows, in the order they are listed.
TABLES = ("iso_ts_15066", "thesis_table_1")
#: Table used when none is named.
DEFAULT_TABLE = "iso_ts_15066"

DATA_PATH = Path(str(resources.files("hrisafe.models").joinpath("body_regions.yaml")))

_N_PER_MM_TO_N_PER_M = 1000.0  # [N/m per N/mm]


@dataclass(frozen=True)
class BodyRegion:
    """One body region of one table, in SI units (pressures in N/cm^2).

    Attributes:
        name: canonical region name (e.g. ``"neck"``, ``"hand_fingers"``).
        table: the table it comes from, one of :data:`TABLES`.
        quasi_static_force: maximum permissible quasi-static (clamping) force [N].
        transient_force: maximum permissible transient (impact) force [N]; ``None`` when
            transient contact with the region is not permitted (or no value is known).
        spring_constant: effective spring constant of the region [N/m] (table value in N/mm
            times 1000).
        effective_mass: effective mass of the body region m_H [kg]; ``None`` if unknown.
        pressure_limits: maximum permissible quasi-static pressure per body area [N/cm^2]
            The thesis's table has one entry, ``"psp"``. Every call of :func:`load_region` /
            :func:`load_table` builds fresh records, so changing one changes no other.
        transient_pressure_factor: transient pressure limit = factor * quasi-static limit [-];
            ``None`` when transient contact is not permitted.
        source: citation of every number in the record.
    """

    name: str
    table: str
    quasi_static_force: float  # [N]
    transient_force: float | None  # [N]
    spring_constant: float  # [N/m]
    effective_mass: float | None  # [kg]
    pressure_limits: dict[str, float]  # [N/cm^2] per body area
    transient_pressure_factor: float | None  # [-]
    source: str

    @property
    def transient_permitted(self) -> bool:
        """True when the table gives a transient force limit for this region."""
        return self.transient_force is not None

    @property
    def governing_pressure_area(self) -> str:
        """The body area with the lowest (most restrictive) quasi-static pressure limit."""
        return min(self.pressure_limits, key=self.pressure_limits.__getitem__)

    def pressure_limit(self, body_area: str | None = None, *, transient: bool = False) -> float:
        """Pressure limit [N/cm^2] of ``body_area`` (default: the most restrictive one).

        Args:
            body_area: a key of :attr:`pressure_limits`, or ``None`` for the governing area.
            transient: give the transient limit (quasi-static limit times
                :attr:`transient_pressure_factor`).

        Returns:
            The limit [N/cm^2], or ``None`` if ``transient`` and transient contact is not
            permitted.

        Raises:
            UnknownNameError: ``body_area`` is not one of this region's areas.
        """
        area = self.governing_pressure_area if body_area is None else body_area
        if area not in self.pressure_limits:
            raise UnknownNameError(
                f"body area of region {self.name!r} ({self.table})", area, self.pressure_limits
            )
        limit = self.pressure_limits[area]
        if not transient:
            return limit
        if self.transient_pressure_factor is None:
            return None
        return limit * self.transient_pressure_factor


@functools.cache
def _raw() -> dict:
    """The YAML file, parsed once (callers must not modify it)."""
    # Drake loads on the first table read, not with the table names (the command line's --help)
    from pydrake.common.yaml import yaml_load

    data = yaml_load(filename=str(DATA_PATH))
    tables = data.get("tables", {})
    if set(tables) != set(TABLES):
        raise ConfigError(
            f"{DATA_PATH}: tables must be {', '.join(TABLES)}; got {', '.join(sorted(tables))}"
        )
    return data


def _check_table(table: str) -> None:
    if table not in TABLES:
        raise UnknownNameError("body-region table", table, TABLES)


def aliases(table: str = DEFAULT_TABLE) -> dict[str, str]:
    """Every alias of ``table``'s regions, mapped to the canonical region name.

    Raises:
        UnknownNameError: ``table`` is not one of :data:`TABLES`.
    """
    return dict(_aliases(table))


@functools.cache
def _aliases(table: str) -> tuple[tuple[str, str], ...]:
    _check_table(table)
    regions = _raw()["tables"][table]["regions"]
    out: dict[str, str] = {}
    for name, entry in regions.items():
        for alias in entry.get("aliases") or ():
            if alias in regions or alias in out:
                raise ConfigError(
                    f"{DATA_PATH}: alias {alias!r} of {table}.{name} is already a region or an "
                    "alias of that table"
                )
            out[str(alias)] = name
    return tuple(out.items())


def canonical_name(name: str, table: str = DEFAULT_TABLE) -> str:
    """The canonical name of region ``name`` (a canonical name or an alias) in ``table``.

    Raises:
        UnknownNameError: the table or the name is unknown; the message lists the regions of
            the table and its aliases ("unknown body region 'nek' in table iso_ts_15066; known:
            abdomen, ...; aliases: belly -> abdomen, ...").
    """
    names = region_names(table)
    if name in names:
        return name
    table_aliases = aliases(table)
    if name in table_aliases:
        return table_aliases[name]
    err = UnknownNameError("body region", name, names)
    listed = ", ".join(f"{a} -> {c}" for a, c in sorted(table_aliases.items()))
    err.args = (
        f"unknown body region {name!r} in table {table}; known: {', '.join(names)}"
        + (f"; aliases: {listed}" if listed else ""),
    )
    raise err


def region_names(table: str = DEFAULT_TABLE) -> tuple[str, ...]:
    """Names of the regions of ``table``, in the file's order (head to feet).

    Raises:
        UnknownNameError: ``table`` is not one of :data:`TABLES`.
    """
    _check_table(table)
    return tuple(_raw()["tables"][table]["regions"])


def table_source(table: str = DEFAULT_TABLE) -> str:
    """Citation of ``table`` as a whole (per-region details are in ``BodyRegion.source``).

    Raises:
        UnknownNameError: ``table`` is not one of :data:`TABLES`.
    """
    _check_table(table)
    return " ".join(str(_raw()["tables"][table]["source"]).split())


def load_region(name: str, table: str = DEFAULT_TABLE) -> BodyRegion:
    """One region of one table as a :class:`BodyRegion`; ``name`` may be an alias.

    The record's ``name`` is the canonical one (:func:`canonical_name`).

    Raises:
        UnknownNameError: the table or the region is unknown; the message lists the valid names
            and aliases (:func:`canonical_name`).
    """
    return load_table(table)[canonical_name(name, table)]


def _build_table(table: str) -> dict[str, BodyRegion]:
    raw = _raw()["tables"][table]
    regions = raw["regions"]
    source = " ".join(str(raw["source"]).split())
    if table == "iso_ts_15066":
        out = {name: _iso_region(name, entry, source) for name, entry in regions.items()}
    else:
        iso = _build_table("iso_ts_15066")
        out = {name: _thesis_region(name, entry, source, iso) for name, entry in regions.items()}
    return out


def load_table(table: str = DEFAULT_TABLE) -> dict[str, BodyRegion]:
    """Every region of ``table``, keyed by name, in the file's order (a fresh dict).

    Raises:
        UnknownNameError: ``table`` is not one of :data:`TABLES`.
    """
    _check_table(table)
    return _build_table(table)


def _iso_region(name: str, entry: dict, source: str) -> BodyRegion:
    qs = float(entry["quasi_static_force"])  # [N] Table A.2
    factor = entry["transient_factor"]  # [-] Table A.2 multiplier, or None
    factor = None if factor is None else float(factor)
    note = entry.get("note")
    if note:
        source = f"{source} ({' '.join(str(note).split())})"
    return BodyRegion(
        name=name,
        table="iso_ts_15066",
        quasi_static_force=qs,
        transient_force=None if factor is None else factor * qs,
        spring_constant=float(entry["spring_constant"]) * _N_PER_MM_TO_N_PER_M,
        effective_mass=float(entry["effective_mass"]),
        pressure_limits={k: float(v) for k, v in entry["pressure"].items()},
        transient_pressure_factor=factor,
        source=(
            f"{source}; transient limits = quasi-static x {factor:g} (Table A.2 multiplier)"
            if factor is not None
            else f"{source}; transient contact not permitted (no confirmed Table A.2 multiplier)"
        ),
    )


def _thesis_region(name: str, entry: dict, source: str, iso: dict) -> BodyRegion:
    iso_name = entry["iso_region"]
    if iso_name not in iso:
        raise ConfigError(
            f"{DATA_PATH}: thesis_table_1.{name}.iso_region must be an iso_ts_15066 region; "
            f"got {iso_name!r}"
        )
    m_h = iso[iso_name].effective_mass  # [kg] ISO/TS 15066 Table A.3
    note = entry.get("mass_note")
    mass_src = f"m_H = {m_h:g} kg from ISO/TS 15066 Table A.3 region {iso_name!r}"
    if note:
        mass_src += f" ({' '.join(str(note).split())})"
    return BodyRegion(
        name=name,
        table="thesis_table_1",
        quasi_static_force=float(entry["csf"]),  # CSF [N]
        transient_force=float(entry["imf"]),  # IMF [N]
        spring_constant=float(entry["cc"]) * _N_PER_MM_TO_N_PER_M,  # CC [N/mm] -> [N/m]
        effective_mass=m_h,
        pressure_limits={"psp": float(entry["psp"])},  # [N/cm^2]
        transient_pressure_factor=1.0,  # PSP applies to both IMF and CSF (thesis sec. 2)
        source=f"{source}; {mass_src}",
    )


def iso_region_of(name: str) -> str:
    """The ISO/TS 15066 region whose effective mass a ``thesis_table_1`` region uses.

    Raises:
        UnknownNameError: ``name`` is not a region of ``thesis_table_1``.
    """
    return _raw()["tables"]["thesis_table_1"]["regions"][canonical_name(name, "thesis_table_1")][
        "iso_region"
    ]
