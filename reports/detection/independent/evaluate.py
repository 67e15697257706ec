"""Run `rotordx diagnose` on the independent Jeffcott set and score it."""
import json, os, subprocess, sys
from collections import Counter, defaultdict
B = os.environ.get("ROTORDX", "target/release/rotordx")
CLS = ["tight", "slight", "moderate", "severe"]
d = sys.argv[1]
mode = sys.argv[2] if len(sys.argv) > 2 else "rpm"
rows = json.load(open(os.path.join(d, "labels.json")))
res = []
for r in rows:
    if not r["ok"]:
        continue
    fn = os.path.join(d, f"s{r['id']:04d}.csv")
    args = [B, "diagnose", fn, "--json"] + (["--rpm", f"{r['rpm']:.3f}"] if mode == "rpm" else [])
    p = subprocess.run(args, capture_output=True, text=True)
    if p.returncode != 0:
        res.append((r, None, p.stderr.strip()[:120])); continue
    res.append((r, json.loads(p.stdout), None))
ok = [(r, j) for r, j, e in res if j]
errs = [(r["id"], e) for r, j, e in res if e]
print(f"{d} ({mode}): {len(rows)} machines, {len(res)} stable, {len(errs)} errors")
for e in errs[:5]: print("  error", e)
def summary(sel, name):
    healthy = [j for r, j in sel if r["ratio"] == 1.0]
    loose = [(r, j) for r, j in sel if r["ratio"] < 0.5]
    fa = sum(j["severity"] != "tight" for j in healthy)
    det = sum(j["severity"] != "tight" for r, j in loose)
    sev = [(r, j) for r, j in loose if r["ratio"] < 0.01]
    sdet = sum(j["severity"] != "tight" for r, j in sev)
    rec_h = 1 - fa / max(1, len(healthy)); rec_l = det / max(1, len(loose))
    print(f"  {name}: healthy {len(healthy)} FA {fa} ({100*fa/max(1,len(healthy)):.1f} %); loose {len(loose)} found {det} ({100*rec_l:.1f} %); severe found {sdet}/{len(sev)}; balanced {0.5*(rec_h+rec_l):.3f}")
    cm = defaultdict(Counter)
    for r, j in sel:
        cm[CLS[int(r["cls"])]][j["severity"]] += 1
    recs = []
    for c in CLS:
        n = sum(cm[c].values())
        if n: recs.append(cm[c][c] / n)
        print(f"    true {c:9s} n={n:3d} " + " ".join(f"{p}:{cm[c][p]}" for p in CLS))
    print(f"    4-class balanced accuracy {sum(recs)/len(recs):.3f}")
summary(ok, "all")
summary([(r, j) for r, j in ok if r["gravity"] == 0], "no gravity")
summary([(r, j) for r, j in ok if r["gravity"] > 0], "gravity")
summary([(r, j) for r, j in ok if r["ratio"] == 1.0 or r["lifted"] > 0.02], "healthy + loose that lift (>2 % of the time)")
# loose that never lift
nl = [(r, j) for r, j in ok if r["ratio"] < 1.0 and r["lifted"] <= 0.02]
print(f"  loose pedestals that never leave the stiff side: {len(nl)}; read loose {sum(j['severity']!='tight' for r,j in nl)}")
json.dump([{"id": r["id"], "ratio": r["ratio"], "lifted": r["lifted"], "gravity": r["gravity"], "rpm": r["rpm"],
            "severity": j["severity"], "p_loose": j["loose_probability"], "p_model": j["model_loose_probability"],
            "form": j["motion_form"], "pp": j["pp_um"], "warnings": j["warnings"]} for r, j in ok],
          open(os.path.join(d, f"diag_{mode}.json"), "w"), indent=0)
