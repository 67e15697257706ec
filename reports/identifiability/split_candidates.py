# Stage-1 forest settings on train.toml features: held-out family error of log10 k_b1/k_b
# (scikit-learn RandomForestRegressor; paths of the generated datasets below).
import pandas as pd, numpy as np
from sklearn.ensemble import RandomForestRegressor
def load(d):
    L=pd.read_csv(d+'/labels.csv'); F=pd.read_csv(d+'/features.csv'); return L.merge(F,on='id')
tr=load('/work/data/train20k'); ho=load('/work/data/heldout'); hc=load('/work/data/heldout_conf')
feat=[c for c in pd.read_csv('/work/data/heldout/features.csv',nrows=1).columns if c!='id']
t=lambda d: np.log10(d.kb1_ratio)
X=np.nan_to_num(tr[feat].values,nan=-999); y=t(tr).values
for mf,leaf,depth in [('sqrt',3,12),(1.0,3,12),(1.0,10,12),(1.0,20,10),(0.5,10,12)]:
    m=RandomForestRegressor(n_estimators=30,max_depth=depth,min_samples_leaf=leaf,max_features=mf,n_jobs=2,random_state=0).fit(X,y)
    nodes=sum(e.tree_.node_count for e in m.estimators_)
    out=[]
    for nm,h in [('ho',ho),('hc',hc)]:
        fan=h.family=='overhung_fan'
        e=np.abs(m.predict(np.nan_to_num(h[feat].values,nan=-999))-t(h).values)
        out.append(f'{nm} fan {np.median(e[fan]):.3f} ma {np.median(e[~fan]):.3f}')
    print(mf,leaf,depth,nodes,*out,flush=True)
