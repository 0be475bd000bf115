# Peak jerk around keyframes (frames, default 60 and 100) vs the motion's 95th percentile
# (docs/results.md). python3 tools/editing/keyframe_jerk.py MOTION.json [FRAME ...]
import json,math,sys
m=json.load(open(sys.argv[1])); frames=[int(a) for a in sys.argv[2:]]; J=m['joints']; n=m['n_frames']
def jk(f):
    best=0
    for j in range(24):
        d=[J[f+2][j][k]-3*J[f+1][j][k]+3*J[f][j][k]-J[f-1][j][k] for k in range(3)]
        best=max(best, math.sqrt(sum(x*x for x in d))*8000)
    return best
allj=sorted(jk(f) for f in range(1,n-2)); p95=allj[int(0.95*len(allj))]
peaks=[max(jk(f) for f in range(k-3,k+4)) for k in (frames or [60, 100])]
print(sys.argv[1], 'peak jerk near keyframes %s, motion p95 %.0f, max %.0f' % ([round(p) for p in peaks], p95, allj[-1]))
