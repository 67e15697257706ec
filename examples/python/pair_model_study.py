"""What limits the baseline model's four classes (reports/baseline/README.md, "What more
data or another learner would buy").

Rebuilds the baseline model's inputs in numpy from the feature tables of two pair datasets
(`rotordx generate datasets/specs/pairs_train.toml` and `pairs_heldout.toml`): the later
record's shape features and its change against the machine's first (tight) record, as
`rotordx::monitor::change_features` computes them (no mirror augmentation). Then scores,
with scikit-learn's HistGradientBoosting, leave-one-family-out on the training families
(where a choice may be made) and on the held-out families:

  base      the shipped inputs (57 shape + 26 change features), classifier
  reg       the same inputs, a regressor on log10(k_b1/k_b) cut at the class bounds
  extra     + the difference of every other shape feature and 4 more amplitude ratios
  curve     the held-out score against the share of training machines (25 %, 50 %, 100 %)

    OMP_NUM_THREADS=1 python examples/python/pair_model_study.py TRAIN_DIR HELDOUT_DIR [MODE ...]

(OMP_NUM_THREADS=1: on a shared 2-core machine the learner's OpenMP threads otherwise spin
against each other and one fit takes minutes.)
"""

import sys

import numpy as np
import pandas as pd
from sklearn.ensemble import HistGradientBoostingClassifier, HistGradientBoostingRegressor
from sklearn.metrics import balanced_accuracy_score

# Scale-dependent features: not model inputs (rotordx Feature::is_scale_dependent).
SCALE = {"pp_m", "rms_m", "mean_offset_rel", "amp_1x_m", "phase_1x_rad", "orbit_semi_major_m",
         "orbit_semi_minor_m", "orbit_area_m2", "line_snr_db"}
CLASSES = ["tight", "slight", "moderate", "severe"]
BOUNDS = np.log10([0.5, 0.05, 0.01])  # Severity::from_ratio


def load(d):
    f = pd.read_csv(f"{d}/features.csv")
    return f.merge(pd.read_csv(f"{d}/labels.csv"), on="id"), [c for c in f.columns if c != "id"]


def later_and_baseline(df):
    """Each later record with its machine's first record (the tight baseline)."""
    df = df.sort_values("id").reset_index(drop=True)
    first = df.groupby("group")["id"].transform("min").values
    base = df.set_index("id").loc[first].reset_index()
    keep = df["id"].values != first
    return df[keep].reset_index(drop=True), base[keep].reset_index(drop=True)


def change(c, b, names, extra):
    def g(x, n):
        v = x[n].astype(float)
        return v.where(np.isfinite(v))

    def log_ratio(n):
        x, y = g(c, n), g(b, n)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.log(x / y).where((x > 0) & (y > 0))

    def soft_log_ratio(n):
        return np.log((g(c, n).clip(lower=0) + 1e-3) / (g(b, n).clip(lower=0) + 1e-3))

    def diff(n):
        return g(c, n) - g(b, n)

    o = {"chg_amp_1x_y_log": log_ratio("amp_1x_m")}
    amp_z = lambda x: g(x, "amp_1x_m") / g(x, "yz_1x_ratio")  # noqa: E731
    with np.errstate(invalid="ignore", divide="ignore"):
        o["chg_amp_1x_z_log"] = np.log(amp_z(c) / amp_z(b))
    o["chg_yz_1x_log"] = log_ratio("yz_1x_ratio")
    o["chg_inclination_rad"] = (diff("orbit_inclination_rad") + np.pi / 2) % np.pi - np.pi / 2
    o["chg_ellipticity"] = diff("orbit_ellipticity")
    o["chg_precession"] = diff("orbit_precession")
    o["chg_pp_log"] = log_ratio("pp_m")
    o["chg_mean_offset"] = (g(c, "mean_offset_rel") * g(c, "pp_m")
                            - g(b, "mean_offset_rel") * g(b, "pp_m")) / g(b, "pp_m")
    for n in ["ratio_2x", "nl_ratio", "harmonic_ratio", "fractional_ratio", "nl_ratio_z"]:
        o[f"chg_{n}_log"] = soft_log_ratio(n)
    for n in ["nl_score", "nl_frac_score", "nl_upper_score", "truncation_index", "clean_kurtosis",
              "yz_distortion_db", "spectral_entropy"]:
        o[f"chg_{n}"] = diff(n)
    for n in ["nl_score", "nl_frac_score", "nl_upper_score", "ratio_2x", "orbit_ellipticity"]:
        o[f"base_{n}"] = g(b, n)
    o["chg_rpm_rel"] = c["rpm"] / b["rpm"] - 1
    if extra:
        for n in names:
            if n not in SCALE and f"chg_{n}" not in o:
                o[f"diff_{n}"] = diff(n)
        for n in ["rms_m", "orbit_semi_major_m", "orbit_semi_minor_m", "orbit_area_m2"]:
            if n in names:
                o[f"lr_{n}"] = log_ratio(n)
    return pd.DataFrame(o)


def table(d, extra):
    df, names = load(d)
    c, b = later_and_baseline(df)
    shape = [n for n in names if n not in SCALE]
    x = pd.concat([c[shape], change(c, b, names, extra)], axis=1).astype(float)
    y = c["severity"].map({k: i for i, k in enumerate(CLASSES)}).values
    return x, y, c["family"].values, np.log10(c["kb1_ratio"].astype(float).values), c["group"].values


def learner(reg):
    kw = dict(max_iter=300, learning_rate=0.06, max_leaf_nodes=31, l2_regularization=1.0,
              random_state=0)
    return HistGradientBoostingRegressor(**kw) if reg else HistGradientBoostingClassifier(**kw)


def fit_predict(reg, x, y, lk, xt):
    if reg:
        p = learner(True).fit(x, np.clip(lk, -4.5, 0.0)).predict(xt)
        return (p < BOUNDS[0]).astype(int) + (p < BOUNDS[1]) + (p < BOUNDS[2])
    return learner(False).fit(x, y).predict(xt)


def score(mode, train, heldout):
    extra, reg = mode == "extra", mode == "reg"
    x, y, fam, lk, _ = table(train, extra)
    xh, yh, _, _, _ = table(heldout, extra)
    lofo = [balanced_accuracy_score(y[fam == f], fit_predict(reg, x[fam != f], y[fam != f],
                                                             lk[fam != f], x[fam == f]))
            for f in np.unique(fam)]
    ph = fit_predict(reg, x, y, lk, xh)
    print(f"{mode:6} inputs {x.shape[1]:3}  LOFO 4-class {np.mean(lofo):.3f} "
          f"({', '.join(f'{a:.3f}' for a in lofo)})  held-out 4-class "
          f"{balanced_accuracy_score(yh, ph):.3f}  detection {balanced_accuracy_score(yh > 0, ph > 0):.3f}",
          flush=True)


def curve(train, heldout):
    x, y, _, _, g = table(train, False)
    xh, yh, _, _, _ = table(heldout, False)
    machines, rng = np.unique(g), np.random.default_rng(0)
    for share in [0.25, 0.5, 1.0]:
        accs = []
        for _ in range(2 if share < 1 else 1):
            pick = np.isin(g, rng.choice(machines, int(len(machines) * share), replace=False))
            accs.append(balanced_accuracy_score(yh, learner(False).fit(x[pick], y[pick]).predict(xh)))
        print(f"curve  {int(len(machines) * share):4} machines  held-out 4-class "
              f"{', '.join(f'{a:.3f}' for a in accs)}", flush=True)


def main():
    train, heldout, *modes = sys.argv[1:]
    for mode in modes or ["base", "reg", "extra", "curve"]:
        curve(train, heldout) if mode == "curve" else score(mode, train, heldout)


if __name__ == "__main__":
    main()
