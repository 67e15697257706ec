# A mixture toward the no-evidence class prior (reports/detection/README.md, "Calibration
# behind the gate", session 8): for records without confounder-proof line evidence,
#   P'(c) = (1 − ε) P(c) + ε π(c),   π = class shares of the no-evidence records of train.toml,
# ε fitted by minimum NLL on grouped out-of-fold predictions of train.toml (the scikit-learn
# HistGradientBoosting proxy of calibration_by_evidence.py, same features, same gate), then
# applied to the shipped model's gated probabilities on the held-out sets.
# Usage: python3 calibration_mixture.py DATA_DIR DUMP.csv
#   DATA_DIR holds train20k/ (`rotordx generate datasets/specs/train.toml`);
#   DUMP.csv from `cargo run --release --example diagnose_survey -- --dump DUMP.csv HELDOUT…`.
import pandas as pd, numpy as np, sys
from sklearn.ensemble import HistGradientBoostingClassifier as H
from scipy.optimize import minimize_scalar
D, DUMP = sys.argv[1], sys.argv[2]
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
def nll(P,y): return -np.mean(np.log(np.clip(P[np.arange(len(y)),y],1e-12,1)))
def ece(P,y,b=10):
    c=P.max(1); pr=P.argmax(1); e=0
    for i in range(b):
        m=(c>i/b)&(c<=(i+1)/b)
        if m.any(): e+=m.mean()*abs((pr[m]==y[m]).mean()-c[m].mean())
    return e
cls=['tight','slight','moderate','severe']; mp={c:i for i,c in enumerate(cls)}
tr=load('train20k')
feats=[c for c in pd.read_csv(f'{D}/train20k/features.csv',nrows=1).columns if c!='id' and c not in scale_dep]
y=tr.severity.map(mp).values; X=tr[feats].values; ev=evid(tr); ne=~ev
mk=lambda: H(max_iter=200,learning_rate=0.08,max_depth=5,min_samples_leaf=32,random_state=0)
oof=np.zeros((len(y),4)); g=tr.group.values%5
for k in range(5):
    m=g==k; oof[m]=mk().fit(X[~m],y[~m]).predict_proba(X[m])
G=gate(oof,ev)
pi=np.bincount(y[ne],minlength=4)/ne.sum()
mix=lambda P,e: (1-e)*P+e*pi
eps=minimize_scalar(lambda e:nll(mix(G[ne],e),y[ne]),bounds=(0,0.95),method='bounded').x
print('pi',np.round(pi,3),'eps %.3f'%eps)
d=pd.read_csv(DUMP)
for ds,gg in d.groupby('dataset'):
    P=gg[['p_tight','p_slight','p_moderate','p_severe']].values; yy=gg.truth.map(mp).values; e=gg.evidence.values
    Q=P.copy(); Q[~e]=mix(P[~e],eps)
    sus=lambda R: ((R.argmax(1)==0)&(R[:,0]<=0.5)&(yy==0)).sum()
    bal=lambda R: np.mean([(R.argmax(1)[yy==k]==k).mean() for k in range(4)])
    k=gg.kb1_ratio.values
    det=lambda R: 0.5*((R.argmax(1)[k>=1]==0).mean()+(R.argmax(1)[k<0.5]!=0).mean())
    print(ds.split('/')[-1],'ECE %.3f -> %.3f; no-evidence ECE %.3f -> %.3f; class changed %d; healthy suspect %d -> %d of %d; 4-class %.3f -> %.3f; loose/healthy %.3f -> %.3f'%(
        ece(P,yy),ece(Q,yy),ece(P[~e],yy[~e]),ece(Q[~e],yy[~e]),(Q.argmax(1)!=P.argmax(1)).sum(),sus(P),sus(Q),(yy==0).sum(),bal(P),bal(Q),det(P),det(Q)))
