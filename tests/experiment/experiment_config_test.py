"""scripts/experiment's experiment files: the shipped ones load, and a bad field is an error that
names it (no root needed: nothing is run).

  experiment_config_test.py SOURCE_DIR
"""
import os
import subprocess
import sys
import tempfile

src = sys.argv[1]
sys.path.insert(0, os.path.join(src, 'scripts'))
from pfs_experiment import config  # noqa: E402

ok = True
for name, runs_expected in (('ci.yaml', 1), ('matrix.yaml', 24)):
    _, runs = config.load(os.path.join(src, 'config', 'experiments', name))
    if len(runs) != runs_expected:
        print(f'FAIL: {name}: {len(runs)} runs, expected {runs_expected}')
        ok = False
_, runs = config.load(os.path.join(src, 'config', 'experiments', 'matrix.yaml'))
names = [r['name'] for r in runs]
n16 = [r for r in runs if r['name'] == 'matrix/n16-loss40']
if not n16 or n16[0]['vehicles']['count'] != 16 or n16[0]['link']['loss_pct'] != 40:
    print(f'FAIL: matrix.yaml has no n16-loss40 point with 16 vehicles at 40 %: {names}')
    ok = False

bad = {
    'link.loss_pct: must be a number in [0, 100]': 'name: x\nlink: {loss_pct: ten}\n',
    'link.lose_pct: unknown field': 'name: x\nlink: {lose_pct: 10}\n',
    'vehicles.count: must be an integer in [2, 64]': 'name: x\nvehicles: {count: 1}\n',
    'schedule[0].vehicle: must be a vehicle index in [0, 2]': 'name: x\nvehicles: {count: 3}\nschedule: [{at_s: 1, vehicle: 3, out_of_range: true}]\n',
    'phases: their durations add up to 5': 'name: x\nduration_s: 10\nphases: [{name: a, duration_s: 5}]\n',
    'discovery: must be simple or server': 'name: x\ndiscovery: static\n',
    'matrix.axes: link.loss: no such field': 'name: x\nmatrix: {axes: {link.loss: [1, 2]}}\n',
    'name: must be a non-empty string': 'duration_s: 10\n',
}
with tempfile.TemporaryDirectory() as d:
    for expect, text in bad.items():
        path = os.path.join(d, 'bad.yaml')
        open(path, 'w').write(text)
        try:
            config.load(path)
            print(f'FAIL: no error for {text!r} (expected "{expect}")')
            ok = False
        except config.ConfigError as e:
            if expect not in str(e):
                print(f'FAIL: {text!r}: error "{e}", expected it to say "{expect}"')
                ok = False
            else:
                print(f'ok: {e}')
    # The command itself: exit status 2 and the message, before it needs root or a build.
    path = os.path.join(d, 'bad.yaml')
    open(path, 'w').write('name: x\nlink: {delay_ms: -1}\n')
    r = subprocess.run([sys.executable, os.path.join(src, 'scripts', 'experiment'), path],
                       capture_output=True, text=True)
    if r.returncode != 2 or 'link.delay_ms' not in r.stderr:
        print(f'FAIL: scripts/experiment on a bad file: status {r.returncode}, {r.stderr!r}')
        ok = False
print('PASS' if ok else 'FAILED')
sys.exit(0 if ok else 1)
