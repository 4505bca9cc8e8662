"""The gas table: every GADEN gas type, its molecular data, and the scenario's accepted gases."""

from __future__ import annotations

import pytest

from quadgsl import QuadgslError
from quadgsl.scenario import GASES
from quadgsl.scenario.gases import GAS_TABLE, M_AIR, gas, gas_by_gaden_id


def test_every_gaden_id_0_to_13_has_one_gas():
    assert sorted(g.gaden_id for g in GAS_TABLE.values()) == list(range(14))
    for i in range(14):
        assert gas_by_gaden_id(i).gaden_id == i


def test_scenario_gases_come_from_the_table():
    assert tuple(GAS_TABLE) == GASES
    assert "co2" in GASES and "ethanol" in GASES


def test_gaden_spellings_and_case_are_accepted():
    assert gas("flurorine").name == "fluorine"
    assert gas("carbonDioxide").name == "co2"
    assert gas("Methane").gaden_id == 1


def test_unknown_gas_lists_known_names():
    with pytest.raises(QuadgslError, match="known: ethanol, methane"):
        gas("xenon")
    with pytest.raises(QuadgslError, match="GADEN gas_type 14"):
        gas_by_gaden_id(14)


def test_molecular_data_is_physical():
    assert gas("co2").molar_mass == pytest.approx(0.04401)
    # where GADEN's gravity is the pure substance's, it agrees with M / M_air to 3 %
    for name in ("methane", "hydrogen", "chlorine", "butane", "co2", "co", "helium"):
        g = gas(name)
        assert g.specific_gravity == pytest.approx(g.molar_mass / M_AIR, rel=0.03)
    assert gas("hydrogen").specific_gravity < 1 < gas("butane").specific_gravity
