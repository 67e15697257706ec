# Sanity sweep of diagnose on the ma2011 preset at two loose-link dampings c_bl (reports/detection/README.md).
# Usage: python3 sweep_cbl.py 2000,200000   (needs target/release/rotordx; writes /tmp/cb)
import subprocess, json, numpy as np, sys, itertools
import os
B=os.path.join(os.path.dirname(os.path.abspath(__file__)),'../../target/release/rotordx')
os.makedirs('/tmp/cb',exist_ok=True)
rng=np.random.default_rng(1)
cbls=[float(x) for x in sys.argv[1].split(',')]
kbs=[float(x) for x in sys.argv[2].split(',')] if len(sys.argv)>2 else [4e7]
print('cbl kb rpm ratio -> severity P(loose) model_P form pp warnings(L = linear record, S = suspect)')
for cbl,kb,rpm,r in itertools.product(cbls,kbs,[2000,4000,6000],[1,0.3,0.05,0.025,0.0055,0.001]):
    f=f'/tmp/cb/s_{cbl}_{kb}_{rpm}_{r}.csv'
    p=subprocess.run([B,'simulate','--preset','ma2011','--kb1-ratio',str(r),'--kb',str(kb),'--cbl',str(cbl),'--rpm',str(rpm),'--fs','5120','--probes','n6y,n6z','--out',f],capture_output=True,text=True)
    if p.returncode: print('sim fail',p.stderr[:200]); continue
    d=np.genfromtxt(f,delimiter=',',names=True)
    y=d['n6y_um'];z=d['n6z_um']
    for a in (y,z): a+=rng.normal(0,np.std(a)/10**(30/20),a.size)
    np.savetxt(f,np.c_[d['t_s'],y,z],delimiter=',',header='t_s,y_um,z_um',comments='',fmt='%.9g')
    q=subprocess.run([B,'diagnose',f,'--rpm',str(rpm),'--json'],capture_output=True,text=True)
    if q.returncode: print('diag fail',q.stderr[:200]); continue
    j=json.loads(q.stdout)
    w=''.join(('L' if 'linear record' in x else '')+('S' if x.startswith('suspect') else '') for x in j['warnings'])
    print(f"{cbl:8.0f} {kb:.0e} {rpm} {r:7.4f} -> {j['severity']:9s} {j['loose_probability']:.2f} {j['model_loose_probability']:.2f} {j['motion_form']:5s} {j['pp_um']:.1f} {w}",flush=True)
