# A mixture toward the no-evidence class prior (reports/detection/README.md, "Calibration
# behind the gate", session 8): for records without confounder-proof line evidence,
#   P'(c) = (1 − ε) P(c) + ε π(c),   π = class shares of the no-evidence records of train.toml,
# ε fitted by minimum NLL on grouped out-of-fold predictions of train.toml (the proxy of
# proxy.py, same features, same gate), then applied to the shipped model's gated
# probabilities on the held-out sets.
# Usage: python3 calibration_mixture.py DATA_DIR DUMP.csv
#   DATA_DIR holds train20k/ (`rotordx generate datasets/specs/train.toml`);
#   DUMP.csv from `cargo run --release --example diagnose_survey -- --dump DUMP.csv HELDOUT…`.
import pandas as pd, numpy as np, sys
from scipy.optimize import minimize_scalar
from proxy import load, model_features, evid, gate, grouped_oof, nll, ece, CLASS_INDEX
D, DUMP = sys.argv[1], sys.argv[2]
tr = load(D, 'train20k'); feats = model_features(D)
y = tr.severity.map(CLASS_INDEX).values; X = tr[feats].values; ev = evid(tr); ne = ~ev
G = gate(grouped_oof(X, y, tr.group.values), ev)
pi = np.bincount(y[ne], minlength=4) / ne.sum()
mix = lambda P, e: (1 - e) * P + e * pi
eps = minimize_scalar(lambda e: nll(mix(G[ne], e), y[ne]), bounds=(0, 0.95), method='bounded').x
print('pi', np.round(pi, 3), 'eps %.3f' % eps)
d = pd.read_csv(DUMP)
for ds, gg in d.groupby('dataset'):
    P = gg[['p_tight', 'p_slight', 'p_moderate', 'p_severe']].values; yy = gg.truth.map(CLASS_INDEX).values; e = gg.evidence.values
    Q = P.copy(); Q[~e] = mix(P[~e], eps)
    sus = lambda R: ((R.argmax(1) == 0) & (R[:, 0] <= 0.5) & (yy == 0)).sum()
    bal = lambda R: np.mean([(R.argmax(1)[yy == k] == k).mean() for k in range(4)])
    k = gg.kb1_ratio.values
    det = lambda R: 0.5 * ((R.argmax(1)[k >= 1] == 0).mean() + (R.argmax(1)[k < 0.5] != 0).mean())
    print(ds.split('/')[-1], 'ECE %.3f -> %.3f; no-evidence ECE %.3f -> %.3f; class changed %d; healthy suspect %d -> %d of %d; 4-class %.3f -> %.3f; loose/healthy %.3f -> %.3f' % (
        ece(P, yy), ece(Q, yy), ece(P[~e], yy[~e]), ece(Q[~e], yy[~e]), (Q.argmax(1) != P.argmax(1)).sum(), sus(P), sus(Q), (yy == 0).sum(), bal(P), bal(Q), det(P), det(Q)))
