"""What one record can tell: the share of loose records (k_b1/k_b < 0.5) whose
confounder-proof line tests (fractional lines, 3X-6X; -log10 p >= 5 on y or z) give
evidence, by soft-regime fraction, SNR, speed and family.

Usage: python3 evidence_by_regime.py DATASET_DIR [DATASET_DIR ...]
(datasets of feature set 5, e.g. `rotordx generate datasets/specs/train.toml --out D`).
Needs pandas and numpy. Reads only labels.csv and features.csv.
"""
import sys, os
import pandas as pd, numpy as np
def load(d):
    L=pd.read_csv(d+'/labels.csv'); F=pd.read_csv(d+'/features.csv'); return L.merge(F,on='id')
for d in sys.argv[1:]:
    name=os.path.basename(os.path.normpath(d))
    df=load(d)
    df['ev']=(np.maximum.reduce([df.nl_frac_score,df.nl_upper_score,df.nl_frac_score_z.fillna(0),df.nl_upper_score_z.fillna(0)])>=5)
    loose=df[df.kb1_ratio<0.5].copy()
    print(f'## {name}: share of loose records (k_b1/k_b < 0.5) with robust line evidence')
    print('by class:', {s:round(loose[loose.severity==s].ev.mean(),3) for s in ['slight','moderate','severe']})
    loose['sf']=pd.cut(loose.soft_fraction,[0,0.55,0.7,0.8,0.9,0.95,1.0],include_lowest=True)
    print(loose.groupby('sf',observed=True).agg(n=('ev','size'),evidence=('ev','mean'),kb_eq_ratio_median=('kb_eq_ratio','median')).round(3).to_string())
    loose['snr']=pd.cut(loose.snr_db,[0,15,20,30,45])
    print(loose.groupby('snr',observed=True).agg(n=('ev','size'),evidence=('ev','mean')).round(3).to_string())
    loose['spd']=pd.cut(loose.rpm,[1500,2600,3700,4800,5900,7000])
    print(loose.groupby('spd',observed=True).agg(n=('ev','size'),evidence=('ev','mean')).round(3).to_string())
    if loose.family.nunique()>1:
        print(loose.groupby('family').agg(n=('ev','size'),evidence=('ev','mean')).round(3).to_string())
    print()
