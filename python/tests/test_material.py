"""Materials: the presets and their derived constants equal `jkr-contact constants --json`."""

import json

import pytest

import pebble_contact as pc
from conftest import cli


@pytest.mark.parametrize("name", ["ice", "silicate"])
def test_constants_match_the_cli(name):
    ref = cli("jkr-contact", "constants", "--material", name, "--json")
    m = getattr(pc.Material, name)()
    got = m.constants()
    # The CLI may add keys (e.g. the material itself); every derived constant must agree exactly.
    shared = set(got) & set(ref)
    assert len(shared) >= 20, shared  # MaterialConstants has 26 fields
    for key in shared:
        assert ref[key] == got[key], key
    if name == "ice":
        assert got["v_stick_cm_s"] == pytest.approx(595.0, abs=2.0)  # jkr-contact lib doc: ~5.95 m/s


def test_dict_json_and_name_give_the_same_material(tmp_path):
    ice = pc.Material.ice()
    d = ice.to_dict()
    assert d["young_modulus_dyn_cm2"] == 7e10 and ice.r0_cm == 1e-5
    p = tmp_path / "ice.json"
    p.write_text(json.dumps(d))
    assert pc.Material.from_dict(d) == ice == pc.Material.from_json(p) == pc.Material("ice")
    assert pc.Material(p) == ice  # os.PathLike
    # m0 = 4/3 pi r0^3 rho0 = 4.18879e-15 g for ice (r0 = 1e-5 cm, rho = 1 g/cm^3).
    assert ice.monomer_mass_g == pytest.approx(4.18879e-15, rel=1e-5)
    # A Material works wherever a material name does.
    assert pc.contact_model.a_over_rp(ice, 0.2, 600.0) == pc.contact_model.a_over_rp("ice", 0.2, 600.0)


def test_bad_materials_raise(tmp_path):
    d = pc.Material.ice().to_dict()
    d["poisson_ratio"] = 0.7
    with pytest.raises(ValueError, match=r"poisson_ratio = 0.7 is out of range: allowed \(-1, 0.5\)"):
        pc.Material.from_dict(d)
    d = pc.Material.ice().to_dict()
    d["colour"] = "blue"
    with pytest.raises(ValueError, match="colour"):
        pc.Material.from_dict(d)
    with pytest.raises(ValueError, match="not a finite number"):
        pc.Material.from_dict({**pc.Material.ice().to_dict(), "r0_cm": float("inf")})
    with pytest.raises(FileNotFoundError):
        pc.Material.from_json(tmp_path / "m.json")
    with pytest.raises(TypeError):
        pc.Material(3)
