# The noise floor of the edit score comparison of tools/editing/seams.py (docs/results.md
# "Editing"): the last prompt's evaluator score in the same stmc_mtt timeline generated from
# scratch with seed 2 (seams.py's reference) and with seed 3. Both are free samples, so their
# difference is what two seeds give; seams.py's edit-vs-scratch difference is judged against it.
# Usage, from the repository root: python3 tools/editing/score_null.py N [FIRST]
import json, os, statistics, subprocess, sys, tempfile
N = int(sys.argv[1]); FIRST = int(sys.argv[2]) if len(sys.argv) > 2 else 0
STMC = os.environ.get('STMC', 'build/stmc'); TL = 'bench/mtt/stmc_mtt.txt'
blocks = [b for b in open(TL).read().split('\n\n') if b.strip()]
tmp = tempfile.mkdtemp(prefix='stmc_score_null_')

def score(i, seed, text, start):
    rep = os.path.join(tmp, 'r.json')
    subprocess.run([STMC, 'generate', TL, '--index', str(i), '-o', os.path.join(tmp, 'm.json'), '-q',
                    '--threads', '1', '--seed', str(seed), '--report', rep], check=True,
                   capture_output=True)
    for p in json.load(open(rep))['diagnostics']['prompts']:
        if p['text'] == text and abs(p['start_s'] - start) < 1e-6 and p['score'] is not None:
            return p['score']
    return None

diffs = []
for i in range(FIRST, FIRST + N):
    lines = [l for l in blocks[i].split('\n') if l.strip()]
    text, start = lines[-1].split(' # ')[0], float(lines[-1].split(' # ')[1])
    a, b = score(i, 2, text, start), score(i, 3, text, start)
    if a is not None and b is not None:
        diffs.append(b - a)
        print(json.dumps({'index': i, 'seed2': round(a, 4), 'seed3': round(b, 4)}), flush=True)
print('seed 3 - seed 2, same prompt from scratch: median %+.3f, mean %+.3f, |diff| median %.3f, '
      'within 0.02: %d of %d' % (statistics.median(diffs), statistics.mean(diffs),
                                 statistics.median([abs(d) for d in diffs]),
                                 sum(abs(d) <= 0.02 for d in diffs), len(diffs)))
