#!/usr/bin/env python3
"""Markdown rows from the summaries of lattice_study.sh, with the contact-model prediction at the
pebble's own filling factor phi = N_p (r0/r_p)^3. Usage: study_table.py OUTDIR [contact-model]"""
import glob, json, os, subprocess, sys

out = sys.argv[1]
cm = sys.argv[2] if len(sys.argv) > 2 else "target/release/contact-model"
print("| row | N_p | phi | v0 (cm/s) | dt/t_c | outcome / stop | steps | a/r_p ± MC | model a/r_p | N_con |"
      " N_con (r_p/r0)^-2 | model | connections start → end | energy error | momentum error | wall (s) | Mmonomer-steps/s |")
print("|" + "---|" * 17)
for f in sorted(glob.glob(os.path.join(out, "*", "summary.json"))):
    r = json.load(open(f))
    p = r["inputs"]
    n_p = p["monomers_per_pebble"][0]
    phi = n_p * (p["material"]["r0_cm"] / r["r_p_cm"]) ** 3
    v0 = p["params"]["v0_cm_s"]
    res = subprocess.run([cm, "--json", "contact", "--material", p["material"]["name"],
                          "--phi-s", f"{phi:.4f}", "--v0-cm-s", str(v0)], capture_output=True, text=True)
    try:
        mod = json.loads(res.stdout)
        ma, mn = f"{mod['a_over_rp']:.3f}", f"{mod['n_con_norm']:.4f}"
    except ValueError:
        ma = mn = "n/a"
    err = r["a_over_rp_err"] or 0.0
    print(f"| {os.path.basename(os.path.dirname(f))} | {n_p} | {phi:.3f} | {v0:g} | {p['params']['dt_over_tc']} "
          f"| {r['outcome']} / {r['stop_reason']} | {r['steps']} | {r['a_over_rp']:.3f} ± {err:.3f} | {ma} "
          f"| {r['n_con']} | {r['n_con_norm']:.4f} | {mn} | {r['n_connections_initial']} → {r['n_connections_final']} "
          f"| {r['energy_error']:.1e} | {r['momentum_error']:.0e} | {r['wall_s']:.0f} | {r['monomer_steps_per_s'] / 1e6:.2f} |")
