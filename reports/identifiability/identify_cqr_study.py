# Conformalized quantile regression (CQR, Romano et al. 2019) against the shipped symmetric
# conformal interval around a median booster: scikit-learn proxies (HGB, absolute-error and
# quantile losses, 300 rounds, depth 6, leaves >= 30) on 60 % of train.toml's machines, 20 %
# calibrate, 20 % test; coverage overall and split by the physics label `contact` (the pedestal
# reached its upper stop delta1). Measured in session 9, not shipped (README section 5).
# Usage: python3 identify_cqr_study.py   (reads /work/data/{train20k,heldout,heldout_conf,heldout_comp})
import pandas as pd, numpy as np, sys
from sklearn.ensemble import HistGradientBoostingRegressor as HR
import os, sys
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'detection'))
import proxy
D='/work/data'
def load(ds): return proxy.load(D, ds)
tr=load('train20k')
feats=proxy.all_features(D)
g=tr.group.values; rng=np.random.default_rng(0); ug=rng.permutation(np.unique(g))
n=len(ug); fit=set(ug[:int(.6*n)]); cal=set(ug[int(.6*n):int(.8*n)]); tst=set(ug[int(.8*n):])
mf=np.array([x in fit for x in g]); mc=np.array([x in cal for x in g]); mt=np.array([x in tst for x in g])
X=tr[feats].values
hs={ds:load(ds) for ds in ['heldout','heldout_conf','heldout_comp']}
P=dict(max_iter=300,learning_rate=0.08,max_depth=6,min_samples_leaf=30,random_state=0)
for target in ['delta1_m','kb1_ratio']:
    y=np.log10(tr[target].values)
    med=HR(loss='absolute_error',**P).fit(X[mf],y[mf])
    lo=HR(loss='quantile',quantile=0.05,**P).fit(X[mf],y[mf])
    hi=HR(loss='quantile',quantile=0.95,**P).fit(X[mf],y[mf])
    cap = 0.0 if target=='kb1_ratio' else np.inf
    # symmetric conformal around the median
    q=np.quantile(np.abs(med.predict(X[mc])-y[mc]), 0.9*(1+1/mc.sum()))
    # CQR
    e=np.maximum(lo.predict(X[mc])-y[mc], y[mc]-hi.predict(X[mc]))
    Q=np.quantile(e, 0.9*(1+1/mc.sum()))
    def ev(name, Xs, ys, contact):
        m=med.predict(Xs)
        a_lo, a_hi = m-q, np.minimum(m+q,cap)
        b_lo, b_hi = np.minimum(lo.predict(Xs)-Q, m), np.minimum(np.maximum(hi.predict(Xs)+Q, m), cap)
        ca=(ys>=a_lo)&(ys<=a_hi); cb=(ys>=b_lo)&(ys<=b_hi)
        s=f'{target:9s} {name:13s} n {len(ys):5d} sym cov {ca.mean():.3f} width {np.median(a_hi-a_lo):.2f} | CQR cov {cb.mean():.3f} width {np.median(b_hi-b_lo):.2f}'
        for cv in [False, True]:
            k=contact==cv
            if k.sum(): s+=f' | contact={cv} n {k.sum()} sym {ca[k].mean():.3f} cqr {cb[k].mean():.3f} w {np.median((b_hi-b_lo)[k]):.2f}'
        print(s, flush=True)
    ev('train-test', X[mt], y[mt], tr.contact.values[mt].astype(bool))
    for ds,d in hs.items():
        ev(ds, d[feats].values, np.log10(d[target].values), d.contact.values.astype(bool))
