"""Independent check of `rotordx diagnose`: a lumped Jeffcott-type rotor with a loose left
pedestal, integrated by fixed-step RK4 in numpy (no code shared with rotordx).

DOFs per machine (y vertical up, z horizontal): disc, left journal, right journal, left
pedestal.  Left oil film between journal and pedestal; right oil film to ground; pedestal
to foundation: vertical piecewise-linear link (k_b below 0, k_b1 on [0, d1], k_b above,
continuous), horizontal linear.  Optional gravity.  Output: left journal y, z (um) + noise.
"""
import csv, json, math, os, sys
import numpy as np

def draw(n, seed):
    rng = np.random.default_rng(seed)
    lu = lambda a, b, size=n: np.exp(rng.uniform(np.log(a), np.log(b), size))
    p = {}
    p["md"] = rng.uniform(10, 60, n)
    p["mj"] = p["md"] * rng.uniform(0.05, 0.1, n)
    p["mp"] = rng.uniform(5, 40, n)
    p["ks"] = lu(5e6, 5e7)
    for side in "lr":
        p[f"k{side}y"] = lu(5e7, 3e8)
        p[f"k{side}z"] = p[f"k{side}y"] * rng.uniform(0.5, 1.5, n)
        p[f"c{side}y"] = p[f"k{side}y"] * lu(1e-5, 5e-5)
        p[f"c{side}z"] = p[f"k{side}z"] * lu(1e-5, 5e-5)
        p[f"k{side}x"] = p[f"k{side}y"] * rng.uniform(0.0, 0.1, n)   # cross-coupling
    p["kb"] = lu(2e7, 4e8)
    p["kpz"] = p["kb"] * rng.uniform(1, 5, n)
    p["cbl"] = lu(1e3, 5e3)
    p["cpz"] = lu(1e3, 5e3)
    p["d1"] = lu(5e-6, 1e-3)
    cls = rng.integers(0, 4, n)
    if os.environ.get("HEALTHY_SHARE"):
        share = float(os.environ["HEALTHY_SHARE"])
        cls = np.where(rng.random(n) < share, 0, cls)
    exact = 1.0 if os.environ.get("HEALTHY_SHARE") else 0.5
    r = np.where(cls == 0, np.where(rng.random(n) < exact, 1.0, lu(0.5, 1.0)),
        np.where(cls == 1, lu(0.05, 0.5), np.where(cls == 2, lu(0.01, 0.05), lu(1e-4, 0.01))))
    p["ratio"] = r
    p["cls"] = cls
    p["rpm"] = rng.uniform(1500, 7000, n)
    p["me"] = lu(2e-4, 3e-3)           # unbalance kg*m (poorly balanced: 5-50 um p-p)
    p["gravity"] = np.where(rng.random(n) < 0.5, 9.81, 0.0)
    p["snr"] = rng.uniform(20, 40, n)
    conf = os.environ.get("CONFOUNDERS") is not None
    p["f2x"] = rng.uniform(0, 0.3, n) * conf          # 2X force / unbalance force
    p["runout1"] = rng.uniform(0, 2.0, n) * conf      # probe slow roll 1X, um
    p["runout2"] = rng.uniform(0, 0.5, n) * conf      # probe slow roll 2X, um
    p["rph1"] = rng.uniform(0, 2 * np.pi, n)
    p["rph2"] = rng.uniform(0, 2 * np.pi, n)
    return p

def simulate(p, fs=5120.0, sub=8, settle=3.0, rec=2.0):
    n = len(p["md"])
    dt = 1.0 / (fs * sub)
    W = p["rpm"] * 2 * np.pi / 60
    m = np.stack([p["md"], p["md"], p["mj"], p["mj"], p["mj"], p["mj"], p["mp"], p["mp"]], 1)
    # static sag: gravity on every mass
    g = p["gravity"]
    kb, kb1, d1 = p["kb"], p["kb"] * p["ratio"], p["d1"]
    def link(y):
        return np.where(y < 0, kb * y, np.where(y <= d1, kb1 * y, kb1 * d1 + kb * (y - d1)))
    def acc(t, x, v):
        yd, zd, yj, zj, yr, zr, yp, zp = x.T
        vyd, vzd, vyj, vzj, vyr, vzr, vyp, vzp = v.T
        ks = p["ks"]
        f = np.zeros_like(x)
        # shaft
        f[:, 0] = -ks * (yd - yj) - ks * (yd - yr) - 1e-4 * ks * (2 * vyd - vyj - vyr)
        f[:, 1] = -ks * (zd - zj) - ks * (zd - zr) - 1e-4 * ks * (2 * vzd - vzj - vzr)
        f[:, 2] = -ks * (yj - yd) - 1e-4 * ks * (vyj - vyd)
        f[:, 3] = -ks * (zj - zd) - 1e-4 * ks * (vzj - vzd)
        f[:, 4] = -ks * (yr - yd) - 1e-4 * ks * (vyr - vyd)
        f[:, 5] = -ks * (zr - zd) - 1e-4 * ks * (vzr - vzd)
        # left film (journal vs pedestal), cross-coupled
        ry, rz, sy, sz = yj - yp, zj - zp, vyj - vyp, vzj - vzp
        fly = -p["kly"] * ry - p["klx"] * rz - p["cly"] * sy
        flz = -p["klz"] * rz + p["klx"] * ry - p["clz"] * sz
        f[:, 2] += fly; f[:, 3] += flz
        f[:, 6] -= fly; f[:, 7] -= flz
        # right film to ground
        f[:, 4] += -p["kry"] * yr - p["krx"] * zr - p["cry"] * vyr
        f[:, 5] += -p["krz"] * zr + p["krx"] * yr - p["crz"] * vzr
        # pedestal to foundation
        f[:, 6] += -link(yp) - p["cbl"] * vyp
        f[:, 7] += -p["kpz"] * zp - p["cpz"] * vzp
        # unbalance at disc, gravity
        fu = p["me"] * W ** 2
        f[:, 0] += fu * (np.cos(W * t) + p["f2x"] * np.cos(2 * W * t))
        f[:, 1] += fu * (np.sin(W * t) + p["f2x"] * np.sin(2 * W * t))
        f[:, 0::2] -= (g[:, None] * m[:, 0::2])
        return f / m
    x = np.zeros((n, 8)); v = np.zeros((n, 8))
    nset = int(round(settle * fs)) * sub
    nrec = int(round(rec * fs))
    out = np.zeros((n, nrec, 2))
    lifted = np.zeros(n)
    t = 0.0
    def step(t, x, v):
        a1 = acc(t, x, v)
        x2, v2 = x + 0.5 * dt * v, v + 0.5 * dt * a1
        a2 = acc(t + 0.5 * dt, x2, v2)
        x3, v3 = x + 0.5 * dt * v2, v + 0.5 * dt * a2
        a3 = acc(t + 0.5 * dt, x3, v3)
        x4, v4 = x + dt * v3, v + dt * a3
        a4 = acc(t + dt, x4, v4)
        xn = x + dt / 6 * (v + 2 * v2 + 2 * v3 + v4)
        vn = v + dt / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
        return xn, vn
    for _ in range(nset):
        x, v = step(t, x, v); t += dt
    for k in range(nrec):
        out[:, k, 0] = x[:, 2]; out[:, k, 1] = x[:, 3]
        lifted += x[:, 6] >= 0
        for _ in range(sub):
            x, v = step(t, x, v); t += dt
    return out, lifted / nrec

def main():
    outdir, n, seed = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    os.makedirs(outdir, exist_ok=True)
    p = draw(n, seed)
    out, lifted = simulate(p)
    rng = np.random.default_rng(seed + 1)
    fs = 5120.0
    rows = []
    for i in range(n):
        sig = out[i] * 1e6
        ok = np.all(np.isfinite(sig)) and np.abs(sig).max() < 2000
        rec = {k: float(p[k][i]) for k in p}
        rec["id"] = i; rec["ok"] = bool(ok); rec["lifted"] = float(lifted[i])
        if ok:
            tt = np.arange(len(sig)) / fs
            th = 2 * np.pi * p["rpm"][i] / 60 * tt
            for c, ph in ((0, 0.0), (1, -np.pi / 2)):
                sig[:, c] += p["runout1"][i] * np.cos(th + p["rph1"][i] + ph) \
                    + p["runout2"][i] * np.cos(2 * th + p["rph2"][i] + 2 * ph)
            noisy = sig.copy()
            for c in range(2):
                ac = sig[:, c] - sig[:, c].mean()
                sd = ac.std() / 10 ** (p["snr"][i] / 20)
                noisy[:, c] += rng.normal(0, sd, len(ac))
            fn = os.path.join(outdir, f"s{i:04d}.csv")
            with open(fn, "w") as f:
                f.write("t_s,y_um,z_um\n")
                for k in range(len(noisy)):
                    f.write(f"{k / fs:.7f},{noisy[k, 0]:.5f},{noisy[k, 1]:.5f}\n")
            rec["pp_y_um"] = float(np.ptp(sig[:, 0]))
        rows.append(rec)
    with open(os.path.join(outdir, "labels.json"), "w") as f:
        json.dump(rows, f)

if __name__ == "__main__":
    main()
