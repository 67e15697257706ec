# Calibration by evidence state (reports/detection/README.md, "Calibration behind the gate").
# A scikit-learn HistGradientBoosting proxy of the shipped model, on the same features and the
# same gate: grouped out-of-fold predictions of train.toml, a temperature fitted on the
# no-evidence records only, applied to the held-out sets.
# Usage: python3 calibration_by_evidence.py DATA_DIR   (DATA_DIR holds train20k/, heldout/,
# heldout_conf/, heldout_comp/ as written by `rotordx generate`)
import numpy as np, sys
from scipy.optimize import minimize_scalar
from proxy import load, model_features, evid, gate, proxy, grouped_oof, nll, ece, CLASS_INDEX
D = sys.argv[1]
def temper(P, T):
    L = np.log(np.clip(P, 1e-12, 1)) / T; L -= L.max(1, keepdims=True); Q = np.exp(L); return Q / Q.sum(1, keepdims=True)
tr = load(D, 'train20k'); feats = model_features(D)
y = tr.severity.map(CLASS_INDEX).values; X = tr[feats].values; ev = evid(tr)
G = gate(grouped_oof(X, y, tr.group.values), ev)
for e in [True, False]:
    m = ev == e; print('train OOF ev=%s n=%d conf %.3f acc %.3f' % (e, m.sum(), G[m].max(1).mean(), (G[m].argmax(1) == y[m]).mean()))
Tne = minimize_scalar(lambda T: nll(temper(G[~ev], T), y[~ev]), bounds=(0.3, 6), method='bounded').x
Te = minimize_scalar(lambda T: nll(temper(G[ev], T), y[ev]), bounds=(0.3, 6), method='bounded').x
print('T_none %.3f  T_evidence %.3f' % (Tne, Te))
clf = proxy().fit(X, y)
for ds in ['heldout', 'heldout_conf', 'heldout_comp']:
    d = load(D, ds); yy = d.severity.map(CLASS_INDEX).values; e = evid(d)
    P = gate(clf.predict_proba(d[feats].values), e)
    Q = P.copy(); Q[~e] = temper(P[~e], Tne)
    Q2 = Q.copy(); Q2[e] = temper(P[e], Te)
    sus = lambda R: ((R.argmax(1) == 0) & (R[:, 0] < 0.5) & (yy == 0)).sum()
    print(ds, 'gated ECE %.3f -> T_none %.3f -> both %.3f ; healthy suspect %d -> %d of %d' % (ece(P, yy), ece(Q, yy), ece(Q2, yy), sus(P), sus(Q), (yy == 0).sum()))
