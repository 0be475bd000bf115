# The noise floor of the waypoint skating comparison (docs/results.md "Editing"): foot skating of
# the same timelines as tools/editing/waypoints.py, without waypoints, at seed s and at seed
# s + 100. Both are free samples of one timeline, so any spread between them is sampling noise:
# how often one lands within +10% of the other is what a per-case test can expect at best.
# Usage, from the repository root: python3 tools/editing/skating_null.py [SEEDS]
import json, os, statistics, subprocess, sys, tempfile
STMC = os.environ.get('STMC', 'build/stmc')
SEEDS = int(sys.argv[1]) if len(sys.argv) > 1 else 4
FIRST_SEED = int(os.environ.get('STMC_FIRST_SEED', '1'))
TEXTS = [('walk forward', 6.0), ('walk in a circle', 8.0), ('jog forward', 5.0),
         ('walk forward and turn left', 7.0)]
ALL = ['left arm', 'right arm', 'legs', 'spine', 'head']
tmp = tempfile.mkdtemp(prefix='stmc_null_')

def skating(tl, seed):
    p, rep = os.path.join(tmp, 'tl.json'), os.path.join(tmp, 'r.json')
    json.dump(tl, open(p, 'w'))
    subprocess.run([STMC, 'generate', p, '-o', os.path.join(tmp, 'm.json'), '--seed', str(seed),
                    '--threads', '1', '-q', '--report', rep], check=True, capture_output=True)
    return json.load(open(rep))['diagnostics']['foot_skating_cm_s']

rows = []
for text, dur in TEXTS:
    tl = {'tracks': [{'intervals': [{'text': text, 'start': 0, 'end': dur, 'bodyparts': ALL}]}]}
    for s in range(FIRST_SEED, FIRST_SEED + SEEDS):
        a, b = skating(tl, s), skating(tl, s + 100)
        rows.append((a, b))
        print(json.dumps({'text': text, 'seed': s, 'free': round(a, 2), 'other_seed': round(b, 2)}),
              flush=True)
ratio = [b / a for a, b in rows]
print('cases %d; seed s+100 over seed s: median ratio %.2f, within +10%%: %d/%d; '
      'mean over mean %.2f' % (len(rows), statistics.median(ratio), sum(r <= 1.1 for r in ratio),
                               len(rows), statistics.mean(b for _, b in rows) /
                               statistics.mean(a for a, _ in rows)))
