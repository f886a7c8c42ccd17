"""The units the project's key names carry (``steady_error_m`` -> ``m``), so that a table's
header can say ``steady error [m]``."""

#: Unit suffixes of key names and their units, the longest first (``_N_m`` before ``_m``).
KEY_UNITS = (
    ("_N_per_cm2", "N/cm^2"),
    ("_Ns_m", "N s/m"),
    ("_rad_s", "rad/s"),
    ("_N_m", "N/m"),
    ("_Nm", "N m"),
    ("_m_s", "m/s"),
    ("_kg", "kg"),
    ("_m", "m"),
    ("_N", "N"),
    ("_s", "s"),
    ("_J", "J"),
)


def _suffix(key: str) -> tuple[str, str]:
    """(suffix, unit) of a key's unit suffix, or ("", "") without one."""
    return next(((s, u) for s, u in KEY_UNITS if key.endswith(s)), ("", ""))


def key_unit(key: str) -> str | None:
    """The unit a key's suffix names (``damping_Ns_m`` -> ``N s/m``), or None."""
    return _suffix(key)[1] or None


def key_header(key: str) -> str:
    """A table header for a key: its name in words and its unit (``stiffness_N_m`` ->
    ``stiffness [N/m]``); a key without a unit suffix in words only."""
    suffix, unit = _suffix(key)
    words = key.removesuffix(suffix).replace("_", " ") if suffix else key.replace("_", " ")
    return f"{words} [{unit}]" if unit else words
