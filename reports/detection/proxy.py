# Shared pieces of the calibration studies in this folder (calibration_by_evidence.py,
# calibration_mixture.py) and of the proxy studies in ../identifiability: the dataset reader, the gate's evidence rule and odds factor as
# `diagnose` applies them, the scikit-learn HistGradientBoosting proxy of the shipped model
# with its grouped out-of-fold predictions, and the metrics.
import pandas as pd, numpy as np
from sklearn.ensemble import HistGradientBoostingClassifier as H

# Features the shipped model leaves out (absolute amplitude, DC, 1X phase).
SCALE_DEP = {'pp_m', 'rms_m', 'mean_offset_rel', 'amp_1x_m', 'phase_1x_rad', 'orbit_semi_major_m',
             'orbit_semi_minor_m', 'orbit_area_m2', 'line_snr_db'}
CLASSES = ['tight', 'slight', 'moderate', 'severe']
CLASS_INDEX = {c: i for i, c in enumerate(CLASSES)}

def load(data_dir, ds):
    f = pd.read_csv(f'{data_dir}/{ds}/features.csv'); l = pd.read_csv(f'{data_dir}/{ds}/labels.csv')
    return f.merge(l, on='id')

def all_features(data_dir, ds='train20k'):
    """Every feature column (identify's stage 1 reads them all)."""
    return [c for c in pd.read_csv(f'{data_dir}/{ds}/features.csv', nrows=1).columns if c != 'id']

def model_features(data_dir, ds='train20k'):
    cols = pd.read_csv(f'{data_dir}/{ds}/features.csv', nrows=1).columns
    return [c for c in cols if c != 'id' and c not in SCALE_DEP]

def evid(d):
    """classify::RobustEvidence: −log10 p ≥ 5 with a content ≥ 1e-3 of 1X (fractional or 3X–6X)."""
    s = lambda c: d[c].fillna(0).values if c in d else np.zeros(len(d))
    fs = np.maximum(s('nl_frac_score'), s('nl_frac_score_z')); us = np.maximum(s('nl_upper_score'), s('nl_upper_score_z'))
    fc = np.maximum(s('fractional_ratio'), s('fractional_ratio_z'))
    uc = np.sqrt(sum(s(c)**2 for c in ['ratio_3x', 'ratio_4x', 'ratio_5x', 'ratio_6x']))
    return ((fs >= 5) & (fc >= 1e-3)) | ((us >= 5) & (uc >= 1e-3))

def gate(P, ev, lam=1/9):
    """classify::gate_probabilities: the loose odds × λ on rows without evidence."""
    Q = P.copy(); Q[~ev, 1:] *= lam; return Q / Q.sum(1, keepdims=True)

def proxy():
    return H(max_iter=200, learning_rate=0.08, max_depth=5, min_samples_leaf=32, random_state=0)

def grouped_oof(X, y, groups, folds=5):
    """Out-of-fold class probabilities, machines (groups) never split across folds."""
    oof = np.zeros((len(y), len(CLASSES))); g = groups % folds
    for k in range(folds):
        m = g == k; oof[m] = proxy().fit(X[~m], y[~m]).predict_proba(X[m])
    return oof

def nll(P, y): return -np.mean(np.log(np.clip(P[np.arange(len(y)), y], 1e-12, 1)))

def ece(P, y, b=10):
    c = P.max(1); pr = P.argmax(1); e = 0
    for i in range(b):
        m = (c > i / b) & (c <= (i + 1) / b)
        if m.any(): e += m.mean() * abs((pr[m] == y[m]).mean() - c[m].mean())
    return e
