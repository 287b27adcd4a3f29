"""The notebook-style example of docs/python.md; its printed numbers are the ones quoted there.

Run from the repository root after `pip install ./python`:
    python python/examples/quickstart.py
"""

import numpy as np

import pebble_contact as pc

cm = pc.contact_model

# 1. One number, as `contact-model contact --material ice --phi-s 0.2 --v0-cm-s 600 --json`.
print("a/r_p(ice, phi_s = 0.2, v0 = 600 cm/s) =", cm.a_over_rp("ice", phi_s=0.2, v0_cm_s=600))

# 2. A curve: vectorised over v0, the small-v0 power law beside it (paper Fig. 4 / Fig. 9).
v0 = np.geomspace(1.0, 1e4, 5)
sol = cm.contact("ice", 0.1, v0)
law = cm.power_law_a_over_rp("ice", 0.1, v0)
for v, x, p, s in zip(v0, sol["a_over_rp"], law, sol["saturated"]):
    print(f"v0 = {v:8.1f} cm/s  a/r_p = {x:.4f}  power law = {p:.4f}  saturated = {s}")
print("reachable maximum:", cm.saturation("ice", 0.1))

# 3. Materials and their derived constants.
ice = pc.Material.ice()
c = ice.constants()
print(f"ice: v_stick = {c['v_stick_cm_s']:.1f} cm/s, E_roll = {c['e_roll_erg']:.4e} erg, "
      f"t_c = {c['t_c_s']:.4e} s")

# 4. The comet 67P inversion: the table as numpy columns, the summary as a dict.
t = pc.comet.table("ice", t_agg_pa=1.5, points=5)
print(t)
print("phi_p :", np.round(t["phi_p"], 3))
print("v0    :", np.round(t["v0_cm_s"], 3), "cm/s")
s = pc.comet.summary()
print(f"P_c = {s['p_c_pa']:.1f} Pa; ice phi_p > {s['materials'][0]['phi_p_min']:.3f}")
