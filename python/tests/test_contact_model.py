"""The contact model through the bindings gives the CLI's numbers to the last bit (the same
Rust code; the CLI prints shortest round-trip floats, so float equality is bit equality), and
bad input raises ValueError / OSError with the Rust message."""

import math

import numpy as np
import pytest

import pebble_contact as pc
from conftest import cli

CM = pc.contact_model


def test_done_when_command_prints_the_cli_number():
    # issue 22 "Done when": the same number as `contact-model contact ... --json`.
    py = CM.a_over_rp("ice", phi_s=0.2, v0_cm_s=600)
    ref = cli("contact-model", "contact", "--material", "ice", "--phi-s", 0.2, "--v0-cm-s", 600,
              "--json")["a_over_rp"]
    assert repr(py) == repr(ref) and py == ref


CASES = [
    # (material, phi_s, v0_cm_s, model): model 1 and 2, both materials, saturated ones included
    # (ice phi_s = 0.1 saturates above ~2.8e3 cm/s, contact-model bench notes).
    ("ice", 0.2, 600.0, 1), ("ice", 0.1, 1e4, 1), ("silicate", 0.4, 3.0, 1),
    ("ice", 0.3, 1e-6, 1), ("silicate", 0.2, 120.0, 2), ("ice", 0.15, 5e4, 2),
]


@pytest.mark.parametrize("material,phi_s,v0,model", CASES)
def test_contact_matches_the_cli_bit_for_bit(material, phi_s, v0, model):
    ref = cli("contact-model", "contact", "--material", material, "--phi-s", phi_s,
              "--v0-cm-s", v0, "--model", model, "--json")
    got = CM.contact(material, phi_s, v0, model=model)
    assert got == ref  # dict of floats and a bool: exact equality


@pytest.mark.parametrize("material,phi_s,x,model", [("ice", 0.2, 0.1, 1), ("silicate", 0.3, 0.05, 2)])
def test_v0_and_power_law_match_the_cli(material, phi_s, x, model):
    ref = cli("contact-model", "v0", "--material", material, "--phi-s", phi_s,
              "--a-over-rp", x, "--model", model, "--json")["v0_cm_s"]
    assert CM.v0_cm_s(material, phi_s, x, model=model) == ref
    ref = cli("contact-model", "power-law", "--material", material, "--phi-s", phi_s,
              "--v0-cm-s", 7.0, "--model", model, "--json")["a_over_rp"]
    assert CM.power_law_a_over_rp(material, phi_s, 7.0, model=model) == ref


def test_paper_power_law_matches_the_cli():
    ref = cli("contact-model", "power-law", "--material", "ice", "--phi-s", 0.2, "--v0-cm-s", 7.0,
              "--paper", "--json")["a_over_rp"]
    assert CM.power_law_a_over_rp("ice", 0.2, 7.0, paper=True) == ref
    with pytest.raises(ValueError, match="model = 2"):
        CM.power_law_a_over_rp("ice", 0.2, 7.0, paper=True, model=2)


def test_arrays_give_the_scalar_results_elementwise_with_the_input_shape():
    v0 = np.geomspace(1e-3, 1e4, 12).reshape(3, 4)
    got = CM.contact("ice", 0.1, v0)
    assert got["a_over_rp"].shape == (3, 4) and got["saturated"].dtype == np.bool_
    for k, v in np.ndenumerate(v0):
        one = CM.contact("ice", 0.1, float(v))
        for key in ("a_over_rp", "phi_e", "n_con_norm", "saturated"):
            assert got[key][k] == one[key]
    # Lists work too; the largest v0 is beyond ice phi_s = 0.1's reachable maximum.
    assert list(CM.contact("ice", 0.1, [1.0, 1e4])["saturated"]) == [False, True]


def test_v0_inverts_a_over_rp():
    # Round trip of Eq. 14 and its Newton inverse: relative error 1e-12 (the lib doc test's).
    x = np.linspace(0.01, 0.5, 20)
    back = CM.a_over_rp("silicate", 0.3, CM.v0_cm_s("silicate", 0.3, x))
    assert np.max(np.abs(back / x - 1)) < 1e-12


def test_n_con_is_the_normalised_value_times_rp_over_r0_squared():
    # Eq. 15: N_con = N_con_norm (r_p/r0)^2; r0 = 1e-5 cm for ice, r_p = 44 r0 -> factor 1936.
    norm = CM.n_con("ice", 0.2, 0.1)
    full = CM.n_con("ice", 0.2, 0.1, r_p_cm=44e-5)
    assert math.isclose(full, norm * 44.0**2, rel_tol=1e-14)
    # ... and N_con_norm = C_con phi_e (a/r_p)^2 with C_con = 0.72 (one rounding per product).
    assert math.isclose(norm, 0.72 * CM.phi_e("ice", 0.2, 0.1) * 0.1 * 0.1, rel_tol=1e-15)


def test_saturation_and_strict_inverse():
    s = CM.saturation("ice", 0.1)
    assert s["kind"] in ("pebble_radius", "close_packing") and s["v0_max_cm_s"] > 0
    assert CM.a_over_rp("ice", 0.1, 2 * s["v0_max_cm_s"]) == s["a_over_rp_max"]
    with pytest.raises(ValueError, match="exceeds the largest reachable v0"):
        CM.a_over_rp("ice", 0.1, 2 * s["v0_max_cm_s"], strict=True)


@pytest.mark.parametrize("kwargs,match", [
    (dict(phi_s=0.9), "phi_s = 0.9 is out of range"),
    (dict(phi_s=float("nan")), "phi_s = NaN is out of range"),
    (dict(v0_cm_s=-1.0), "v0_cm_s = -1 is out of range"),
    (dict(v0_cm_s=[1.0, 0.0]), r"v0_cm_s\[1\].*v0_cm_s = 0 is out of range"),
    (dict(model=3), "model = 3 is out of range"),
    (dict(c=-1.0), "is out of range"),
    (dict(material="granite"), "unknown material 'granite'"),
    (dict(material={"name": "x", "r0_cm": 1e-5}), "material dict"),
])
def test_bad_values_raise_value_error(kwargs, match):
    args = dict(material="ice", phi_s=0.2, v0_cm_s=600.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        CM.contact(**args)


def test_a_missing_material_file_raises_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError, match="missing.json"):
        CM.contact(str(tmp_path / "missing.json"), 0.2, 600.0)


def test_wrong_types_raise_type_error():
    with pytest.raises(TypeError, match="v0_cm_s"):
        CM.contact("ice", 0.2, "fast")


def test_fit_matches_the_cli(tmp_path):
    data = tmp_path / "synth.csv"
    cli("contact-model", "synth", "--out", data, "--seed", 3, "--json")
    for what in ("c", "c-con", "c2"):
        ref = cli("contact-model", "fit", "--data", data, "--what", what, "--json")
        got = CM.fit(data, what)
        assert got == ref  # every key, the sigma^2 curve included, bit for bit
    # Synthetic data made with C = 1.5 (the synth default) and 0.05 dex noise: C within 10 %.
    assert abs(CM.fit(data)["best"] / 1.5 - 1) < 0.1
    with pytest.raises(ValueError, match='what = "k" is not a fit target'):
        CM.fit(data, "k")
    with pytest.raises(FileNotFoundError):
        CM.fit(tmp_path / "none.csv")
    with pytest.raises(IsADirectoryError):
        CM.fit(tmp_path)
    bad = tmp_path / "bad.csv"
    bad.write_text("material,phi_s\nice,0.2\n")
    with pytest.raises(ValueError, match="bad.csv"):
        CM.fit(bad)


def test_submodule_imports_and_constants():
    import pebble_contact.contact_model as cm2
    assert cm2 is CM
    assert CM.PHI_MAX == math.sqrt(2) * math.pi / 6
    assert (CM.C_DEFAULT, CM.C_CON_DEFAULT, CM.C2_DEFAULT) == (1.5, 0.72, 7.1)
