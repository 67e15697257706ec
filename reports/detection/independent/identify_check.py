"""`rotordx identify` (stage 1) on the independent lumped rotor: median |log10 error| of
k_b1/k_b and the 90 % interval coverage, over loose records whose pedestal lifts."""
import json, math, os, subprocess, sys
import numpy as np
B = os.environ.get("ROTORDX", "target/release/rotordx")
for d in sys.argv[1:]:
    rows = json.load(open(os.path.join(d, "labels.json")))
    err, cov = [], []
    for r in rows:
        if not r["ok"] or r["ratio"] >= 0.5 or r["lifted"] <= 0.02:
            continue
        p = subprocess.run([B, "identify", os.path.join(d, f"s{r['id']:04d}.csv"),
                            "--rpm", f"{r['rpm']:.3f}", "--json"], capture_output=True, text=True)
        if p.returncode != 0:
            continue
        k = next(x for x in json.loads(p.stdout)["stage1"] if x["name"] == "kb1_ratio")
        err.append(abs(math.log10(k["value"] / r["ratio"])))
        lo, hi = k["interval90"]
        cov.append(lo <= r["ratio"] <= hi)
    print(f"{d}: {len(err)} lifting loose records, median |log10 error| of k_b1/k_b "
          f"{np.median(err):.3f} decades, 90 % interval coverage {100 * np.mean(cov):.1f} %")
