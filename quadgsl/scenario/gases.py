"""The gases a scenario may release: every gas type GADEN lists, plus their molecular data.

:data:`GAS_TABLE` maps a quadgsl gas name to a :class:`Gas`. GADEN numbers its gas types
(``gas_type`` in a GADEN simulation config, 0..13); :func:`gas_by_gaden_id` maps that id back.
The specific gravities are GADEN's own (the buoyancy its filament simulator applies, relative to
air = 1), so a scenario imported from GADEN rises or sinks as it does there; the molar masses are
textbook values (kg/mol) of the pure substance, or of the stated mixture. Where GADEN's specific
gravity differs from ``molar_mass / M_AIR`` (ethanol, propanol, acetone, biogas, smoke) the
``source`` text says so.

Which sensor models respond to which gas is the sensors' business
(:mod:`quadgsl.plume.sensors`); this table only says which gases exist.
"""

from __future__ import annotations

from dataclasses import dataclass

from quadgsl import QuadgslError

#: Molar mass of dry air (kg/mol), the reference of :attr:`Gas.specific_gravity`.
M_AIR = 0.028965

_GADEN_SG = "specific gravity: GADEN's SpecificGravity table (gaden core GasType)"


@dataclass(frozen=True)
class Gas:
    """One gas type.

    ``name``: the quadgsl name (lower case, as written in a scenario's ``source.gas``);
    ``gaden_id``: GADEN's ``gas_type`` number (0..13); ``molar_mass``: kg/mol, in (0, 1];
    ``specific_gravity``: density relative to air at the same temperature and pressure, in
    (0, 10] (> 1 sinks, < 1 rises); ``source``: where the numbers come from.
    """

    name: str
    gaden_id: int
    molar_mass: float  # kg/mol
    specific_gravity: float  # relative to air
    source: str

    def __post_init__(self) -> None:
        if not 0.0 < self.molar_mass <= 1.0:
            raise QuadgslError(
                f"gas {self.name}: molar_mass {self.molar_mass} not in (0, 1] kg/mol"
            )
        if not 0.0 < self.specific_gravity <= 10.0:
            raise QuadgslError(
                f"gas {self.name}: specific_gravity {self.specific_gravity} not in (0, 10]"
            )

    @property
    def ideal_specific_gravity(self) -> float:
        """``molar_mass / M_AIR``: the ideal-gas specific gravity of the pure substance."""
        return self.molar_mass / M_AIR


def _g(name: str, gid: int, molar_g: float, sg: float, note: str = "") -> Gas:
    src = f"molar mass: {molar_g} g/mol (textbook); {_GADEN_SG}" + (f"; {note}" if note else "")
    return Gas(name, gid, molar_g / 1000.0, sg, src)


_GASES: tuple[Gas, ...] = (
    _g("ethanol", 0, 46.07, 1.0378, "GADEN's gravity is below the pure vapour's 1.59"),
    _g("methane", 1, 16.04, 0.5537),
    _g("hydrogen", 2, 2.016, 0.0696),
    _g("propanol", 3, 60.10, 1.23, "1-propanol; GADEN's gravity is below the pure vapour's 2.07"),
    _g("chlorine", 4, 70.90, 2.48),
    _g("fluorine", 5, 38.00, 1.31, "GADEN spells it 'flurorine'"),
    _g("acetone", 6, 58.08, 1.4529, "GADEN's gravity is below the pure vapour's 2.01"),
    _g("neon", 7, 20.18, 0.7),
    _g("helium", 8, 4.003, 0.138),
    _g("biogas", 9, 27.23, 0.8, "mixture 60 % CH4 + 40 % CO2 by volume; GADEN's gravity 0.8"),
    _g("butane", 10, 58.12, 2.0061),
    _g("co2", 11, 44.01, 1.52, "GADEN's carbonDioxide"),
    _g("co", 12, 28.01, 0.967, "GADEN's carbonMonoxide"),
    _g("smoke", 13, 28.97, 0.89, "taken as air by mass; GADEN's 0.89 models it as warm"),
)

#: Every gas by quadgsl name, in GADEN id order.
GAS_TABLE: dict[str, Gas] = {g.name: g for g in _GASES}

#: Other spellings accepted by :func:`gas` (GADEN's names, the chemical formulas), lower case.
GAS_ALIASES: dict[str, str] = {
    "flurorine": "fluorine",
    "carbondioxide": "co2",
    "carbon dioxide": "co2",
    "carbon_dioxide": "co2",
    "carbonmonoxide": "co",
    "carbon monoxide": "co",
    "carbon_monoxide": "co",
    "ch4": "methane",
    "h2": "hydrogen",
    "c4h10": "butane",
}


def gas(name: str) -> Gas:
    """The gas called ``name`` (a quadgsl name or a :data:`GAS_ALIASES` spelling, any case)."""
    key = str(name).strip().lower()
    key = GAS_ALIASES.get(key, key)
    if key not in GAS_TABLE:
        raise QuadgslError(f"gas {name!r} is not known (known: {', '.join(GAS_TABLE)})")
    return GAS_TABLE[key]


def gas_by_gaden_id(gaden_id: int) -> Gas:
    """The gas of GADEN's ``gas_type`` number ``gaden_id`` (0..13)."""
    for g in _GASES:
        if g.gaden_id == gaden_id:
            return g
    known = ", ".join(f"{g.gaden_id} {g.name}" for g in _GASES)
    raise QuadgslError(f"GADEN gas_type {gaden_id!r} is not a GADEN gas (known: {known})")


__all__ = ["GAS_ALIASES", "GAS_TABLE", "M_AIR", "Gas", "gas", "gas_by_gaden_id"]
