# Foot skating and waypoint error of root waypoints, per method, against the same timeline
# without waypoints (docs/results.md "Editing"). The waypoints are fixed by a rule, not chosen
# by looking at results: for text X and seed s, the pelvis of the free motion of seed s + 50 at
# half time and 0.1 s before the end, rotated about the start by 0° (even s) or 35° (odd s), so
# the path is one the model walks, but not the one seed s walks (and half of them turn).
# Usage, from the repository root: python3 tools/editing/waypoints.py [SEEDS] [METHODS...]
import json, math, os, statistics, subprocess, sys, tempfile, time
STMC = os.environ.get('STMC', 'build/stmc')
SEEDS = int(sys.argv[1]) if len(sys.argv) > 1 else 4
FIRST_SEED = int(os.environ.get("STMC_FIRST_SEED", "1"))  # held-out runs: 5
METHODS = sys.argv[2:] or ['projection', 'reconstruction']
TEXTS = [('walk forward', 6.0), ('walk in a circle', 8.0), ('jog forward', 5.0),
         ('walk forward and turn left', 7.0)]
ALL = ['left arm', 'right arm', 'legs', 'spine', 'head']
tmp = tempfile.mkdtemp(prefix='stmc_wp_')

def run(tl, seed, extra=()):
    p = os.path.join(tmp, 'tl.json'); json.dump(tl, open(p, 'w'))
    out, rep = os.path.join(tmp, 'm.json'), os.path.join(tmp, 'r.json')
    t0 = time.time()
    subprocess.run([STMC, 'generate', p, '-o', out, '--seed', str(seed), '--threads', '1', '-q',
                    '--report', rep, *extra], check=True, capture_output=True)
    return json.load(open(out)), json.load(open(rep)), time.time() - t0

rows = []
for text, dur in TEXTS:
    tl = {'tracks': [{'intervals': [{'text': text, 'start': 0, 'end': dur, 'bodyparts': ALL}]}]}
    for s in range(FIRST_SEED, FIRST_SEED + SEEDS):
        ref, _, _ = run(tl, s + 50)
        a = math.radians(0 if s % 2 == 0 else 35)
        x0, y0 = ref['trans'][0][0], ref['trans'][0][1]
        wps = []
        for t in (dur / 2, dur - 0.1):
            x, y = ref['trans'][round(t * 20)][:2]
            dx, dy = x - x0, y - y0
            wps.append({'time': t, 'x': round(x0 + math.cos(a) * dx - math.sin(a) * dy, 3),
                        'y': round(y0 + math.sin(a) * dx + math.cos(a) * dy, 3)})
        _, free, tf = run(tl, s)
        row = {'text': text, 'seed': s, 'free': free['diagnostics']['foot_skating_cm_s'], 'free_s': tf}
        for m in METHODS:
            _, r, tw = run(dict(tl, constraints={'waypoints': wps}), s, ('--waypoint-method', m))
            row[m] = r['diagnostics']['foot_skating_cm_s']
            row[m + '_err_cm'] = max(r['constraints']['waypoint_error_m']) * 100
            row[m + '_s'] = tw
        rows.append(row)
        print(json.dumps({k: (round(v, 2) if isinstance(v, float) else v) for k, v in row.items()}), flush=True)

print('cases', len(rows))
print('free skating: median %.2f cm/s, mean %.2f' % (statistics.median(r['free'] for r in rows), statistics.mean(r['free'] for r in rows)))
for m in METHODS:
    ratio = [r[m] / r['free'] for r in rows]
    print('%s: skating median %.2f cm/s, mean %.2f; ratio to free: median %.2f, mean %.2f; within 10%%: %d/%d; '
          'mean skating over mean free: %.2f; waypoint error max %.2f cm; wall median %.2f s (free %.2f s)' % (
              m, statistics.median(r[m] for r in rows), statistics.mean(r[m] for r in rows),
              statistics.median(ratio), statistics.mean(ratio), sum(x <= 1.1 for x in ratio), len(rows),
              statistics.mean(r[m] for r in rows) / statistics.mean(r['free'] for r in rows),
              max(r[m + '_err_cm'] for r in rows), statistics.median(r[m + '_s'] for r in rows),
              statistics.median(r['free_s'] for r in rows)))
