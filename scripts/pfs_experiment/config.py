"""An experiment file (config/experiments/*.yaml): read, checked field by field, expanded into runs.

Every error names the field, e.g. `link.loss_pct: must be a number in [0, 100], got 'ten'`.
docs/experiments.md describes the fields.
"""
import copy
import itertools

import yaml


class ConfigError(Exception):
    pass


DEFAULTS = {
    'name': None,
    'description': '',
    'duration_s': 15.0,
    'warmup_s': 5.0,
    'warmup_until_heard_s': 0.0,
    'seed': 1,
    'domains': {'service': 0, 'v2v': 1},
    'discovery': 'simple',
    'discovery_server': {'rate_bytes_per_s': 0.0},
    'vehicles': {
        'count': 2,
        'senders': None,
        'first_id': 1,
        'scene': 'inner_city',
        'sim_args': [],
        'pfsd': {},
        'per_vehicle': {},
    },
    'link': {
        'loss_pct': 0.0,
        'tx_loss_pct': 0.0,
        'delay_ms': 2.0,
        'jitter_ms': 1.0,
        'rate_bytes_per_s': 10000.0,
        'queue_bytes': 4000,
        'burst_bytes': 1600,
    },
    'channel': {'rate_bytes_per_s': 0.0, 'queue_bytes': 64000},
    'phases': [],
    'schedule': [],
    'report': {'timeline_pair': None},
    'matrix': None,
}

LINK_KEYS = ('loss_pct', 'tx_loss_pct', 'delay_ms', 'jitter_ms')


def _merge(base, over, path=''):
    """Deep merge of `over` into a copy of `base`; an unknown key of a known section is an error
    (except under the free-form pfsd and per_vehicle sections)."""
    out = copy.deepcopy(base)
    for k, v in over.items():
        here = f'{path}{k}'
        if isinstance(base, dict) and base and k not in base and path not in ('vehicles.pfsd.', 'vehicles.per_vehicle.') \
                and not path.startswith(('vehicles.pfsd.', 'vehicles.per_vehicle.')):
            raise ConfigError(f'{here}: unknown field (known: {", ".join(sorted(base))})')
        if isinstance(v, dict) and isinstance(out.get(k), dict) and k not in ('matrix',):
            out[k] = _merge(out[k], v, here + '.')
        else:
            out[k] = copy.deepcopy(v)
    return out


def _num(cfg, dotted, lo=None, hi=None, integer=False):
    node = cfg
    for part in dotted.split('.'):
        node = node[part]
    ok = isinstance(node, (int, float)) and not isinstance(node, bool)
    if ok and integer and int(node) != node:
        ok = False
    if ok and lo is not None and node < lo:
        ok = False
    if ok and hi is not None and node > hi:
        ok = False
    if not ok:
        rng = f' in [{lo}, {hi}]' if lo is not None and hi is not None else (f' >= {lo}' if lo is not None else '')
        raise ConfigError(f'{dotted}: must be {"an integer" if integer else "a number"}{rng}, got {node!r}')
    return node


def _check_link(d, where):
    for k in LINK_KEYS:
        if k in d:
            v = d[k]
            hi = 100 if k.endswith('pct') else 10000
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not 0 <= v <= hi:
                raise ConfigError(f'{where}.{k}: must be a number in [0, {hi}], got {v!r}')


def check(cfg):
    """Checks one run's configuration (after matrix expansion); returns it."""
    if not isinstance(cfg.get('name'), str) or not cfg['name'] or any(c in cfg['name'] for c in ' \t'):
        raise ConfigError(f'name: must be a non-empty string without spaces, got {cfg.get("name")!r}')
    _num(cfg, 'duration_s', 1, 3600)
    _num(cfg, 'warmup_s', 0, 600)
    _num(cfg, 'warmup_until_heard_s', 0, 600)
    _num(cfg, 'seed', 0, 2**31, integer=True)
    _num(cfg, 'domains.service', 0, 232, integer=True)
    _num(cfg, 'domains.v2v', 0, 232, integer=True)
    _num(cfg, 'discovery_server.rate_bytes_per_s', 0)
    if cfg['discovery'] not in ('simple', 'server'):
        raise ConfigError(f'discovery: must be simple or server, got {cfg["discovery"]!r}')
    n = _num(cfg, 'vehicles.count', 2, 64, integer=True)
    if cfg['vehicles']['senders'] is None:
        cfg['vehicles']['senders'] = n
    _num(cfg, 'vehicles.senders', 0, n, integer=True)
    _num(cfg, 'vehicles.first_id', 1, 2**31, integer=True)
    if not isinstance(cfg['vehicles']['scene'], str):
        raise ConfigError(f'vehicles.scene: must be a scene name or file, got {cfg["vehicles"]["scene"]!r}')
    if not isinstance(cfg['vehicles']['sim_args'], list) or not all(isinstance(a, (str, int, float)) for a in cfg['vehicles']['sim_args']):
        raise ConfigError('vehicles.sim_args: must be a list of strings')
    if not isinstance(cfg['vehicles']['pfsd'], dict):
        raise ConfigError('vehicles.pfsd: must be a mapping (merged into each vehicle\'s pfsd.yaml)')
    pv = cfg['vehicles']['per_vehicle']
    if not isinstance(pv, dict):
        raise ConfigError('vehicles.per_vehicle: must be a mapping from vehicle index to overrides')
    for idx, o in pv.items():
        if not isinstance(idx, int) or not 0 <= idx < n:
            raise ConfigError(f'vehicles.per_vehicle.{idx}: the key must be a vehicle index in [0, {n - 1}]')
        if not isinstance(o, dict):
            raise ConfigError(f'vehicles.per_vehicle.{idx}: must be a mapping')
        for k in o:
            if k not in ('scene', 'sim_args', 'pfsd', 'receive_only', 'link'):
                raise ConfigError(f'vehicles.per_vehicle.{idx}.{k}: unknown field (known: link, pfsd, receive_only, scene, sim_args)')
        if 'link' in o:
            _check_link(o['link'], f'vehicles.per_vehicle.{idx}.link')
    _check_link(cfg['link'], 'link')
    _num(cfg, 'link.rate_bytes_per_s', 0)
    _num(cfg, 'link.queue_bytes', 200, integer=True)
    _num(cfg, 'link.burst_bytes', 1514, integer=True)
    _num(cfg, 'channel.rate_bytes_per_s', 0)
    _num(cfg, 'channel.queue_bytes', 1600, integer=True)
    if not isinstance(cfg['phases'], list):
        raise ConfigError('phases: must be a list')
    total = 0.0
    for i, ph in enumerate(cfg['phases']):
        if not isinstance(ph, dict) or not isinstance(ph.get('name'), str):
            raise ConfigError(f'phases[{i}]: must be a mapping with a name')
        for k in ph:
            if k not in ('name', 'duration_s') + LINK_KEYS:
                raise ConfigError(f'phases[{i}].{k}: unknown field (known: name, duration_s, {", ".join(LINK_KEYS)})')
        d = ph.get('duration_s')
        if not isinstance(d, (int, float)) or d <= 0:
            raise ConfigError(f'phases[{i}].duration_s: must be a positive number, got {d!r}')
        _check_link(ph, f'phases[{i}]')
        total += d
    if cfg['phases'] and abs(total - cfg['duration_s']) > 1e-6:
        raise ConfigError(f'phases: their durations add up to {total} s, duration_s is {cfg["duration_s"]} s')
    if not isinstance(cfg['schedule'], list):
        raise ConfigError('schedule: must be a list')
    for i, ev in enumerate(cfg['schedule']):
        if not isinstance(ev, dict):
            raise ConfigError(f'schedule[{i}]: must be a mapping')
        for k in ev:
            if k not in ('at_s', 'vehicle', 'out_of_range') + LINK_KEYS:
                raise ConfigError(f'schedule[{i}].{k}: unknown field (known: at_s, vehicle, out_of_range, {", ".join(LINK_KEYS)})')
        at = ev.get('at_s')
        if not isinstance(at, (int, float)) or not 0 <= at <= cfg['duration_s']:
            raise ConfigError(f'schedule[{i}].at_s: must be a time in [0, duration_s] (seconds after the warm-up), got {at!r}')
        v = ev.get('vehicle')
        if not isinstance(v, int) or isinstance(v, bool) or not 0 <= v < n:
            raise ConfigError(f'schedule[{i}].vehicle: must be a vehicle index in [0, {n - 1}], got {v!r}')
        if 'out_of_range' in ev and not isinstance(ev['out_of_range'], bool):
            raise ConfigError(f'schedule[{i}].out_of_range: must be true or false')
        _check_link(ev, f'schedule[{i}]')
    tp = cfg['report'].get('timeline_pair')
    if tp is not None and (not isinstance(tp, list) or len(tp) != 2 or not all(isinstance(x, int) and 0 <= x < n for x in tp)):
        raise ConfigError(f'report.timeline_pair: must be [sender index, receiver index], got {tp!r}')
    return cfg


def _set_dotted(cfg, dotted, value, where):
    node = cfg
    parts = dotted.split('.')
    for p in parts[:-1]:
        if not isinstance(node, dict) or p not in node:
            raise ConfigError(f'{where}: {dotted}: no such field')
        node = node[p]
    if not isinstance(node, dict) or (parts[-1] not in node and not dotted.startswith('vehicles.pfsd')):
        raise ConfigError(f'{where}: {dotted}: no such field')
    node[parts[-1]] = copy.deepcopy(value)


def load(path):
    """The runs of an experiment file: one, or the matrix's points (name = name/point)."""
    try:
        raw = yaml.safe_load(open(path))
    except yaml.YAMLError as e:
        raise ConfigError(f'{path}: not YAML: {e}')
    except OSError as e:
        raise ConfigError(f'{path}: {e.strerror}')
    if not isinstance(raw, dict):
        raise ConfigError(f'{path}: must be a mapping')
    cfg = _merge(DEFAULTS, raw)
    matrix = cfg.pop('matrix')
    if matrix is None:
        return cfg['name'], [check(cfg)]
    if not isinstance(matrix, dict):
        raise ConfigError('matrix: must be a mapping')
    for k in matrix:
        if k not in ('axes', 'when', 'extra'):
            raise ConfigError(f'matrix.{k}: unknown field (known: axes, when, extra)')
    axes = matrix.get('axes') or {}
    if not isinstance(axes, dict) or not all(isinstance(v, list) and v for v in axes.values()):
        raise ConfigError('matrix.axes: must map dotted fields to non-empty lists of values')
    runs = []
    keys = list(axes)
    for combo in itertools.product(*(axes[k] for k in keys)):
        c = copy.deepcopy(cfg)
        label = []
        for k, v in zip(keys, combo):
            _set_dotted(c, k, v, 'matrix.axes')
            label.append(f'{k.split(".")[-1].replace("_pct", "").replace("count", "n")}{v}')
        for j, w in enumerate(matrix.get('when') or []):
            if not isinstance(w, dict) or not isinstance(w.get('match'), dict) or not isinstance(w.get('set'), dict):
                raise ConfigError(f'matrix.when[{j}]: must have match and set mappings')
            if all(dict(zip(keys, combo)).get(mk) == mv for mk, mv in w['match'].items()):
                for sk, sv in w['set'].items():
                    _set_dotted(c, sk, sv, f'matrix.when[{j}].set')
        c['name'] = f'{cfg["name"]}/' + '-'.join(label)
        c['point'] = dict(zip(keys, combo))
        runs.append(c)
    for j, e in enumerate(matrix.get('extra') or []):
        if not isinstance(e, dict) or not isinstance(e.get('name'), str) or not isinstance(e.get('set'), dict):
            raise ConfigError(f'matrix.extra[{j}]: must have a name and a set mapping')
        c = copy.deepcopy(cfg)
        for sk, sv in e['set'].items():
            _set_dotted(c, sk, sv, f'matrix.extra[{j}].set')
        c['name'] = f'{cfg["name"]}/{e["name"]}'
        c['point'] = {'extra': e['name']}
        runs.append(c)
    for r in runs:
        point = r.pop('point')
        check(r)
        r['point'] = point
    return cfg['name'], runs
