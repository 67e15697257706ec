# Calibration by evidence state (reports/detection/README.md, "Calibration behind the gate").
# A scikit-learn HistGradientBoosting proxy of the shipped model, on the same features and the
# same gate: grouped out-of-fold predictions of train.toml, a temperature fitted on the
# no-evidence records only, applied to the held-out sets.
# Usage: python3 calibration_by_evidence.py DATA_DIR   (DATA_DIR holds train20k/, heldout/,
# heldout_conf/, heldout_comp/ as written by `rotordx generate`)
import pandas as pd, numpy as np, sys
D=sys.argv[1]
from sklearn.ensemble import HistGradientBoostingClassifier as H
from scipy.optimize import minimize_scalar
scale_dep={'pp_m','rms_m','mean_offset_rel','amp_1x_m','phase_1x_rad','orbit_semi_major_m','orbit_semi_minor_m','orbit_area_m2','line_snr_db'}
def load(ds):
    f=pd.read_csv(f'{D}/{ds}/features.csv'); l=pd.read_csv(f'{D}/{ds}/labels.csv')
    return f.merge(l,on='id')
def evid(d):
    s=lambda c: d[c].fillna(0).values if c in d else np.zeros(len(d))
    fs=np.maximum(s('nl_frac_score'),s('nl_frac_score_z')); us=np.maximum(s('nl_upper_score'),s('nl_upper_score_z'))
    fc=np.maximum(s('fractional_ratio'),s('fractional_ratio_z')); uc=np.sqrt(sum(s(c)**2 for c in ['ratio_3x','ratio_4x','ratio_5x','ratio_6x']))
    return ((fs>=5)&(fc>=1e-3))|((us>=5)&(uc>=1e-3))
def gate(P,ev,lam=1/9):
    Q=P.copy(); Q[~ev,1:]*=lam; return Q/Q.sum(1,keepdims=True)
def temper(P,T):
    L=np.log(np.clip(P,1e-12,1))/T; L-=L.max(1,keepdims=True); Q=np.exp(L); return Q/Q.sum(1,keepdims=True)
def nll(P,y): return -np.mean(np.log(np.clip(P[np.arange(len(y)),y],1e-12,1)))
def ece(P,y,b=10):
    c=P.max(1); pr=P.argmax(1); e=0
    for i in range(b):
        m=(c>i/b)&(c<=(i+1)/b)
        if m.any(): e+=m.mean()*abs((pr[m]==y[m]).mean()-c[m].mean())
    return e
tr=load('train20k')
feats=[c for c in pd.read_csv(f'{D}/train20k/features.csv',nrows=1).columns if c!='id' and c not in scale_dep]
cls=['tight','slight','moderate','severe']; mp={c:i for i,c in enumerate(cls)}
y=tr.severity.map(mp).values; X=tr[feats].values; ev=evid(tr)
mk=lambda: H(max_iter=200,learning_rate=0.08,max_depth=5,min_samples_leaf=32,random_state=0)
oof=np.zeros((len(y),4)); g=tr.group.values%5
for k in range(5):
    m=g==k; oof[m]=mk().fit(X[~m],y[~m]).predict_proba(X[m])
G=gate(oof,ev)
for e in [True,False]:
    m=ev==e; print('train OOF ev=%s n=%d conf %.3f acc %.3f'%(e,m.sum(),G[m].max(1).mean(),(G[m].argmax(1)==y[m]).mean()))
Tne=minimize_scalar(lambda T:nll(temper(G[~ev],T),y[~ev]),bounds=(0.3,6),method='bounded').x
Te=minimize_scalar(lambda T:nll(temper(G[ev],T),y[ev]),bounds=(0.3,6),method='bounded').x
print('T_none %.3f  T_evidence %.3f'%(Tne,Te))
clf=mk().fit(X,y)
for ds in ['heldout','heldout_conf','heldout_comp']:
    d=load(ds); yy=d.severity.map(mp).values; e=evid(d)
    P=gate(clf.predict_proba(d[feats].values),e)
    Q=P.copy(); Q[~e]=temper(P[~e],Tne)
    Q2=Q.copy(); Q2[e]=temper(P[e],Te)
    sus=lambda R: ((R.argmax(1)==0)&(R[:,0]<0.5)&(yy==0)).sum()
    print(ds,'gated ECE %.3f -> T_none %.3f -> both %.3f ; healthy suspect %d -> %d of %d'%(ece(P,yy),ece(Q,yy),ece(Q2,yy),sus(P),sus(Q),(yy==0).sum()))
