"""Body-region records against the published tables, written out here with their citations."""

import dataclasses

import pytest

from hrisafe.errors import UnknownNameError
from hrisafe.models.body_regions import (
    DEFAULT_TABLE,
    TABLES,
    BodyRegion,
    aliases,
    canonical_name,
    iso_region_of,
    load_region,
    load_table,
    region_names,
)

# ISO/TS 15066:2016 Table A.2 (quasi-static force [N], transient multiplier) and Table A.3
# (effective spring constant [N/mm], effective mass [kg]). Multiplier None: not confirmed,
# transient contact not permitted.
ISO_A2_A3 = {
    "skull_forehead": (130, None, 150, 4.4),
    "face": (65, None, 75, 4.4),
    "neck": (150, None, 50, 1.2),
    "back_shoulders": (210, 2, 35, 40),
    "chest": (140, 2, 25, 40),
    "abdomen": (110, 2, 10, 40),
    "pelvis": (180, 2, 25, 40),
    "upper_arm_elbow": (150, 2, 30, 3),
    "lower_arm_wrist": (160, 2, 40, 2),
    "hand_fingers": (140, 2, 75, 0.6),
    "thighs_knees": (220, 2, 50, 75),
    "lower_legs": (130, 2, 60, 75),
}

# Thesis Table 1 (IFA/BGIA): CSF [N], IMF [N], PSP [N/cm^2], CC [N/mm], and the ISO region whose
# Table A.3 effective mass this project assigns.
THESIS_TABLE_1 = {
    "skull_forehead": (130, 175, 30, 150, "skull_forehead"),
    "face": (65, 90, 20, 75, "face"),
    "neck_sides": (145, 190, 50, 50, "neck"),
    "neck_front_larynx": (35, 35, 10, 10, "neck"),
    "back_shoulders": (210, 250, 70, 35, "back_shoulders"),
    "chest": (140, 210, 45, 25, "chest"),
    "abdomen": (110, 160, 35, 10, "abdomen"),  # "belly"
    "pelvis": (180, 250, 75, 25, "pelvis"),
    "buttocks": (210, 250, 80, 15, "pelvis"),
    "upper_arm_elbow": (150, 190, 50, 30, "upper_arm_elbow"),
    "lower_arm_wrist": (160, 220, 50, 40, "lower_arm_wrist"),  # "lower arm/hand joint"
    "hand_fingers": (135, 180, 60, 75, "hand_fingers"),  # "hand/finger"
    "thighs_knees": (220, 250, 80, 50, "thighs_knees"),  # "thigh/knee"
    "lower_legs": (140, 170, 45, 60, "lower_legs"),  # "lower leg"
    "feet_toes": (125, 160, 45, 75, "lower_legs"),  # "feet/toes/joint"
}


def test_tables_and_default():
    assert TABLES == ("iso_ts_15066", "thesis_table_1")
    assert DEFAULT_TABLE == "iso_ts_15066"
    assert load_region("neck") == load_region("neck", "iso_ts_15066")


@pytest.mark.parametrize("name", list(ISO_A2_A3))
def test_iso_region_matches_tables_a2_a3(name):
    qs, factor, k_n_per_mm, m_h = ISO_A2_A3[name]
    r = load_region(name, "iso_ts_15066")
    assert isinstance(r, BodyRegion)
    assert (r.name, r.table) == (name, "iso_ts_15066")
    assert r.quasi_static_force == qs
    assert r.spring_constant == k_n_per_mm * 1000.0  # N/mm -> N/m
    assert r.effective_mass == m_h
    if factor is None:
        assert r.transient_force is None and not r.transient_permitted
        assert r.transient_pressure_factor is None
        assert r.pressure_limit(transient=True) is None
        assert "not permitted" in r.source
    else:
        assert r.transient_force == factor * qs
        assert r.transient_pressure_factor == factor
    assert "Table A.2" in r.source and "Table A.3" in r.source


def test_iso_pressure_spot_values():
    # Table A.2 quasi-static pressures [N/cm^2].
    assert load_region("skull_forehead").pressure_limits == {
        "middle_of_forehead": 130.0,
        "temple": 110.0,
    }
    assert load_region("neck").pressure_limits == {
        "neck_muscle": 140.0,
        "seventh_neck_muscle": 210.0,
    }
    assert load_region("chest").pressure_limits["sternum"] == 120.0
    assert load_region("lower_arm_wrist").pressure_limits == {
        "radial_bone": 190.0,
        "forearm_muscle": 180.0,
        "arm_nerve": 180.0,
    }
    hand = load_region("hand_fingers")
    assert hand.pressure_limits["forefinger_pad"] == 300.0
    assert hand.pressure_limits["palm"] == 260.0
    assert load_region("lower_legs").pressure_limits == {
        "middle_of_shin": 220.0,
        "calf_muscle": 210.0,
    }


def test_pressure_limit_governing_and_transient():
    chest = load_region("chest")
    # Most restrictive of sternum 120 and pectoral muscle 170 (Table A.2).
    assert chest.governing_pressure_area == "sternum"
    assert chest.pressure_limit() == 120.0
    assert chest.pressure_limit("pectoral_muscle") == 170.0
    assert chest.pressure_limit(transient=True) == 240.0  # x 2, Table A.2 multiplier
    with pytest.raises(UnknownNameError, match="'knee'.*sternum"):
        chest.pressure_limit("knee")


@pytest.mark.parametrize("name", list(THESIS_TABLE_1))
def test_thesis_region_matches_table_1(name):
    csf, imf, psp, cc, iso_name = THESIS_TABLE_1[name]
    r = load_region(name, "thesis_table_1")
    assert r.quasi_static_force == csf
    assert r.transient_force == imf
    assert r.pressure_limits == {"psp": psp}
    assert r.spring_constant == cc * 1000.0
    assert r.transient_pressure_factor == 1.0  # PSP holds for IMF and CSF alike
    assert iso_region_of(name) == iso_name
    assert r.effective_mass == ISO_A2_A3[iso_name][3]
    assert iso_name in r.source and "Table A.3" in r.source and "Table 1" in r.source


def test_thesis_mass_mapping_spot_values_and_assumptions():
    # The thesis's 35 N limit is Table 1 row 1.4's CSF.
    larynx = load_region("neck_front_larynx", "thesis_table_1")
    assert larynx.quasi_static_force == 35.0
    assert larynx.effective_mass == 1.2  # neck, Table A.3
    assert load_region("belly", "thesis_table_1").effective_mass == 40.0  # abdomen
    assert load_region("hand_finger", "thesis_table_1").effective_mass == 0.6
    # The two regions without an ISO counterpart are marked as assumptions.
    for name in ("buttocks", "feet_toes"):
        assert "ASSUMPTION" in load_region(name, "thesis_table_1").source
    assert "ASSUMPTION" not in larynx.source


@pytest.mark.parametrize("table", TABLES)
def test_every_region_loads(table):
    expected = ISO_A2_A3 if table == "iso_ts_15066" else THESIS_TABLE_1
    assert region_names(table) == tuple(expected)  # file order, head to feet
    regions = load_table(table)
    assert list(regions) == list(expected)
    for name, r in regions.items():
        assert r == load_region(name, table)
        assert r.quasi_static_force > 0 and r.spring_constant > 0 and r.effective_mass > 0
        assert r.pressure_limits and all(v > 0 for v in r.pressure_limits.values())


def test_records_are_frozen_and_independent():
    r = load_region("neck")
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.quasi_static_force = 1.0
    r.pressure_limits["neck_muscle"] = 1.0  # a caller's copy only
    assert load_region("neck").pressure_limits["neck_muscle"] == 140.0


def test_unknown_region_lists_valid_names():
    with pytest.raises(UnknownNameError) as err:
        load_region("nek")
    msg = str(err.value)
    assert msg.startswith("unknown body region 'nek' in table iso_ts_15066; known: ")
    for name in ISO_A2_A3:
        assert name in msg
    assert isinstance(err.value, ValueError)
    with pytest.raises(UnknownNameError, match="neck_front_larynx"):
        load_region("larynx", "thesis_table_1")


def test_unknown_table_lists_valid_names():
    for call in (lambda: load_region("neck", "iso"), lambda: load_table("iso")):
        with pytest.raises(UnknownNameError, match="'iso'; known: iso_ts_15066, thesis_table_1"):
            call()
    with pytest.raises(UnknownNameError, match="thesis_table_1"):
        region_names("iso")


# One vocabulary: (alias, table) -> the canonical row it selects. The thesis's Table 1 names
# (section 2.4) and ISO/TS 15066 Annex A's name the same parts differently; ISO's one neck row
# covers the thesis's two (sides 1.3, front/larynx 1.4); the thesis's unqualified neck is its
# most restrictive neck row (35 N).
ALIASES = {
    ("hand_finger", "iso_ts_15066"): ("hand_fingers", 140.0),
    ("hand_finger", "thesis_table_1"): ("hand_fingers", 135.0),
    ("belly", "iso_ts_15066"): ("abdomen", 110.0),
    ("belly", "thesis_table_1"): ("abdomen", 110.0),
    ("neck_front_larynx", "iso_ts_15066"): ("neck", 150.0),
    ("neck_sides", "iso_ts_15066"): ("neck", 150.0),
    ("neck", "thesis_table_1"): ("neck_front_larynx", 35.0),
    ("lower_arm_hand_joint", "iso_ts_15066"): ("lower_arm_wrist", 160.0),
    ("thigh_knee", "thesis_table_1"): ("thighs_knees", 220.0),
    ("lower_leg", "iso_ts_15066"): ("lower_legs", 130.0),
    ("feet_toes_joint", "thesis_table_1"): ("feet_toes", 125.0),
}


@pytest.mark.parametrize(("alias", "table"), list(ALIASES))
def test_alias_selects_the_canonical_row(alias, table):
    canonical, csf = ALIASES[(alias, table)]
    assert canonical_name(alias, table) == canonical
    r = load_region(alias, table)
    assert r == load_region(canonical, table)
    assert r.name == canonical and r.quasi_static_force == csf


def test_names_shared_by_both_tables_are_the_same_part():
    # Every canonical name of one table resolves in the other, except the parts ISO/TS 15066
    # does not cover (buttocks, feet); the pairs agree on the spring constant where the tables
    # describe the same body part (Table A.3 and Table 1 CC share most values).
    iso, thesis = region_names("iso_ts_15066"), region_names("thesis_table_1")
    for name in thesis:
        if name in ("buttocks", "feet_toes"):
            with pytest.raises(UnknownNameError):
                canonical_name(name, "iso_ts_15066")
            continue
        assert canonical_name(name, "iso_ts_15066") in iso
    for name in iso:
        assert canonical_name(name, "thesis_table_1") in thesis
    for name in ("hand_fingers", "abdomen", "lower_arm_wrist", "thighs_knees", "lower_legs"):
        a, b = load_region(name, "iso_ts_15066"), load_region(name, "thesis_table_1")
        assert a.spring_constant == b.spring_constant


def test_unknown_region_lists_the_aliases():
    with pytest.raises(UnknownNameError) as err:
        load_region("hand", "iso_ts_15066")
    msg = str(err.value)
    assert "aliases: " in msg and "hand_finger -> hand_fingers" in msg
    assert "neck_front_larynx -> neck" in msg
    with pytest.raises(UnknownNameError, match="neck -> neck_front_larynx"):
        load_region("nek", "thesis_table_1")
    assert set(aliases("iso_ts_15066")).isdisjoint(region_names("iso_ts_15066"))
