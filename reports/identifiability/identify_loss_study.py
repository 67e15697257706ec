# Which loss lifts identify's k_b1/k_b estimate (README section 5, session 8): scikit-learn
# proxies trained on the same 60 % of train.toml's machines as the shipped stage 1, with the
# same features, scored on the held-out sets (median |log10 error| of k_b1/k_b).
# Usage: python3 identify_loss_study.py   (reads /work/data/{train20k,heldout,heldout_conf,
# heldout_comp} as written by `rotordx generate`; set D below for another location)
import pandas as pd, numpy as np
from sklearn.ensemble import HistGradientBoostingRegressor as HR, RandomForestRegressor as RF
import os, sys
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'detection'))
import proxy
D='/work/data'
def load(ds): return proxy.load(D, ds)
tr=load('train20k')
feats=proxy.all_features(D)
g=tr.group.values; rng=np.random.default_rng(0); ug=np.unique(g); sel=set(rng.choice(ug,int(0.6*len(ug)),replace=False))
m60=np.array([x in sel for x in g])
y=np.log10(tr.kb1_ratio.values); X=tr[feats].values
hs={ds:load(ds) for ds in ['heldout','heldout_conf','heldout_comp']}
def rep(name,pred):
    out=[]
    for ds,d in hs.items():
        e=np.abs(pred(d[feats].values)-np.log10(d.kb1_ratio.values)); out.append('%s %.3f'%(ds,np.median(e)))
        if ds=='heldout': out.append('fan %.3f'%np.median(e[d.family.values=='overhung_fan']))
    print(name,'|',' '.join(out))
rf=RF(n_estimators=30,max_depth=12,min_samples_leaf=30,max_features=None,n_jobs=2,random_state=0).fit(X[m60],y[m60])
rep('RF 60% mean',rf.predict)
rep('RF 60% median-of-trees',lambda Z: np.median(np.stack([t.predict(Z) for t in rf.estimators_]),0))
h=HR(loss='absolute_error',max_iter=300,learning_rate=0.08,max_depth=6,min_samples_leaf=30,random_state=0).fit(X[m60],y[m60])
rep('HGB L1 60%',h.predict)
