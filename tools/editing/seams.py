# Seam jerk of edits vs the base's own prompt boundaries, and the regenerated prompt's evaluator
# score vs the same timeline generated from scratch with the edit's seed (docs/results.md
# "Editing"). Usage, from the repository root: python3 tools/editing/seams.py N
import json, math, subprocess, sys, statistics
N = int(sys.argv[1]); STMC = 'build/stmc'; TL = 'bench/mtt/stmc_mtt.txt'  # run from the repository root
blocks = [b for b in open(TL).read().split('\n\n') if b.strip()]
def jerk_peak(m, b):
    J = m['joints']; n = m['n_frames']; best = 0
    for f in range(max(1, b - 3), min(n - 2, b + 4)):
        for j in range(24):
            d = [J[f+2][j][k] - 3*J[f+1][j][k] + 3*J[f][j][k] - J[f-1][j][k] for k in range(3)]
            best = max(best, math.sqrt(sum(x*x for x in d)) * 20**3)
    return best
edit_peaks, base_peaks, closures, score_diffs = [], [], [], []
def prompt_score(report, text, start):
    for p in report['diagnostics']['prompts']:
        if p['text'] == text and abs(p['start_s'] - start) < 1e-6 and p['score'] is not None:
            return p['score']
    return None
for i in range(N):
    lines = [l for l in blocks[i].split('\n') if l.strip()]
    iv = [(float(l.split(' # ')[1]), float(l.split(' # ')[2])) for l in lines]
    t0, t1 = min(a for a, _ in iv), max(b for _, b in iv)
    # the edit: the interval of the last line (a later prompt, usually on another track)
    s, e = iv[-1]
    subprocess.run([STMC, 'generate', TL, '--index', str(i), '-o', '/tmp/stmc_edit_sb.json', '-q', '--threads', '1', '--seed', '1'], check=True, capture_output=True)
    r = subprocess.run([STMC, 'generate', TL, '--index', str(i), '-o', '/tmp/stmc_edit_se.json', '-q', '--threads', '1', '--seed', '2',
                        '--edit', '/tmp/stmc_edit_sb.json', '--regenerate', '%g-%g' % (s, e), '--report', '/tmp/stmc_edit_sr.json'], check=True, capture_output=True)
    subprocess.run([STMC, 'generate', TL, '--index', str(i), '-o', '/tmp/stmc_edit_sf.json', '-q', '--threads', '1', '--seed', '2',
                    '--report', '/tmp/stmc_edit_sfr.json'], check=True, capture_output=True)
    text = lines[-1].split(' # ')[0]
    se, sf = (prompt_score(json.load(open(f)), text, s) for f in ('/tmp/stmc_edit_sr.json', '/tmp/stmc_edit_sfr.json'))
    if se is not None and sf is not None: score_diffs.append(se - sf)
    base = json.load(open('/tmp/stmc_edit_sb.json')); ed = json.load(open('/tmp/stmc_edit_se.json'))
    c = json.load(open('/tmp/stmc_edit_sr.json'))['constraints']; closures += c['closure_m']
    bounds = [round((x - t0) * 20) for a, b in iv for x in (a, b) if t0 < x < t1]
    eb = [f for sp in c['regenerated_frames'] for f in sp if 0 < f < ed['n_frames']]
    if bounds: base_peaks.append(max(jerk_peak(base, b) for b in bounds))
    if eb: edit_peaks.append(max(jerk_peak(ed, b) for b in eb))
print('timelines', N, 'edits with an inner boundary', len(edit_peaks))
print('median peak seam jerk: edit boundaries %.0f m/s^3, base prompt boundaries %.0f m/s^3' % (statistics.median(edit_peaks), statistics.median(base_peaks)))
print('root closure: median %.1f cm, max %.1f cm' % (100*statistics.median(closures), 100*max(closures)) if closures else 'no closure')
if score_diffs:
    print('regenerated prompt score - from scratch: median %+.3f, mean %+.3f, |diff| median %.3f, within 0.02: %d of %d'
          % (statistics.median(score_diffs), statistics.mean(score_diffs), statistics.median([abs(d) for d in score_diffs]),
             sum(abs(d) <= 0.02 for d in score_diffs), len(score_diffs)))
