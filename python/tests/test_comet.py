"""The comet 67P inversion through the bindings equals `comet67p ... --json` exactly."""

import numpy as np
import pytest

import pebble_contact as pc
from conftest import cli


@pytest.mark.parametrize("material,t_agg", [("ice", 1.5), ("silicate", 100.0)])
def test_table_matches_the_cli(material, t_agg):
    ref = cli("comet67p", "table", "--material", material, "--t-agg-pa", t_agg, "--points", 9,
              "--json")
    t = pc.comet.table(material, t_agg, points=9)
    assert isinstance(t, pc.Table) and t.rows == 9
    assert list(t) == ["phi_p", "a_over_rp", "v0_cm_s", "p_comp_pa", "p_cp_pa", "r_bounce_um"]
    for key in t:
        assert isinstance(t[key], np.ndarray)
        assert list(t[key]) == [row[key] for row in ref], key


def test_point_and_summary_match_the_cli():
    ref = cli("comet67p", "point", "--material", "ice", "--t-agg-pa", 10, "--phi-p", 0.6, "--json")
    assert pc.comet.point("ice", 10.0, 0.6) == ref
    assert pc.comet.summary() == cli("comet67p", "summary", "--json")
    assert pc.comet.summary("silicate") == cli("comet67p", "summary", "--material", "silicate",
                                               "--json")


def test_params_override_like_cli_flags(tmp_path):
    ref = cli("comet67p", "--bulk-density-g-cm3", 0.45, "--diameter-km", 5, "summary", "--json")
    params = {"bulk_density_g_cm3": 0.45, "diameter_km": 5.0}
    assert pc.comet.summary(params=params) == ref
    assert pc.comet.params(params)["bulk_density_g_cm3"] == 0.45
    assert pc.comet.params()["name"] == "67P"
    p = tmp_path / "p.json"
    p.write_text('{"bulk_density_g_cm3": 0.45, "diameter_km": 5.0}')
    assert pc.comet.summary(params=str(p)) == ref


def test_bad_input_raises(tmp_path):
    with pytest.raises(ValueError, match="unknown pebble material 'granite'"):
        pc.comet.table("granite", 1.5)
    with pytest.raises(ValueError, match="bulk_density_g_cm3"):
        pc.comet.summary(params={"bulk_density_g_cm3": -1.0})
    with pytest.raises(ValueError, match="params dict"):
        pc.comet.params({"bulk_density": 0.5})
    with pytest.raises(ValueError, match="t_agg"):
        pc.comet.point("ice", -3.0, 0.6)
    with pytest.raises(FileNotFoundError):
        pc.comet.params(str(tmp_path / "p.json"))
