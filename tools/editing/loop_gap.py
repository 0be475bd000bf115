# Loop gap: last->first frame distance vs the median frame-to-frame distance (docs/results.md).
# python3 tools/editing/loop_gap.py MOTION.json ...
import json,math,sys

def local(m,f):
    q=m['rotations'][f][0]; w,x,y,z=q
    th=math.atan2(2*(w*z+x*y),1-2*(y*y+z*z))
    p=m['joints'][f][0]; out=[]
    for j in m['joints'][f]:
        dx,dy,dz=j[0]-p[0],j[1]-p[1],j[2]-p[2]
        c,s=math.cos(-th),math.sin(-th)
        out.append((c*dx-s*dy,s*dx+c*dy,dz+p[2]))   # pelvis height kept
    return out
def d(a,b): return sum(math.dist(u,v) for u,v in zip(a,b))/len(a)
for f in sys.argv[1:]:
    m=json.load(open(f)); n=m['n_frames']; L=[local(m,t) for t in range(n)]
    steps=sorted(d(L[t],L[t+1]) for t in range(n-1)); med=steps[len(steps)//2]
    gap=d(L[-1],L[0])
    # velocity mismatch: (first-step) vs (last-step) 
    print(f, 'gap %.2f cm, median step %.2f cm, ratio %.2f' % (100*gap, 100*med, gap/med))
