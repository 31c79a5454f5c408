"""The metrics of one run, from the channel's log (channel.csv), the run's meta data and /proc.

Windows: `all` is the measured time (after the warm-up); each phase of the file is a window of
its own. Per ordered pair (sender A, receiver B) and window:
  sent       A's V2V samples that came up A's link in the window (after A's tbf)
  delivered  those of them the channel handed to B's link (matched by vehicle id and stamp)
  app delivery ratio  per receiver and overall: samples B's pfsd accepted (its Status) / samples
             the others published: what reached pfsd, not only its link
  delivery ratio  delivered / published (end to end: A's own queue included; the Status counts
             are interpolated to the window's ends, so at 0 % loss it can read 1.01);
             link delivery ratio: delivered / sent (the channel's loss only)
  latency    delivery time - sample stamp (stamp to reception; one clock: one machine), p50/p99
  link latency  delivery time - time the sample came up A's link, p50/p99
  AoI        every 100 ms, now - stamp of the newest sample of A delivered to B so far: mean, p99, max
Per vehicle: bytes/s it sent (up its link) and received (down its link), split into samples,
discovery and other; CPU (% of one core) and resident memory of its pfsd.
Discovery: A and B have discovered each other when B got A's V2V writer (an SEDP publication
naming rt/pfs/v2v and A's participant) and A got B's V2V reader (SEDP subscription); full
discovery is the last pair's time, from the start of the last pfsd.
"""
import csv
import json
import math
import os
from collections import defaultdict

KINDS = ('sample', 'discovery', 'other')


def pct(xs, q):
    if not xs:
        return float('nan')
    xs = sorted(xs)
    k = (len(xs) - 1) * q
    f = math.floor(k)
    c = min(f + 1, len(xs) - 1)
    return xs[f] + (xs[c] - xs[f]) * (k - f)


def mean(xs):
    return sum(xs) / len(xs) if xs else float('nan')


def read_log(path):
    up, down, lost, qdrop, events = [], [], [], [], []
    with open(path) as f:
        for line in f:
            r = line.rstrip('\n').split(',')
            t = r[0]
            if t == 'U':
                up.append((float(r[1]), int(r[2]), int(r[3]), r[4], r[5], r[6], r[7], r[8], r[9]))
            elif t == 'D':
                down.append((float(r[1]), int(r[2]), int(r[3]), int(r[4]), r[5], r[6], r[7], r[8], r[9]))
            elif t == 'L':
                lost.append((float(r[1]), int(r[2]), int(r[3]), int(r[4]), r[5]))
            elif t == 'Q':
                qdrop.append((float(r[1]), int(r[2]), int(r[3]), r[4]))
            elif t == 'E':
                events.append((float(r[1]), int(r[2]), json.loads(','.join(r[3:]).replace(';', ','))))
    return up, down, lost, qdrop, events


def windows(meta):
    cfg = meta['config']
    w = [('all', meta['t_measure'], meta['t_end'])]
    t = meta['t_measure']
    for ph in cfg['phases']:
        w.append((ph['name'], t, t + ph['duration_s']))
        t += ph['duration_s']
    return w


def analyse(run_dir):
    meta = json.load(open(os.path.join(run_dir, 'run.json')))
    up, down, lost, qdrop, events = read_log(os.path.join(run_dir, 'channel.csv'))
    vehicles = meta['vehicles']
    n = len(vehicles)
    n_ports = len(meta['ports'])
    port_name = {i: f'v{i}' for i in range(n)}
    if n_ports > n:
        port_name[n] = 'ds'
    # Samples by identity: (vid, stamp) -> (uplink time, sender port).
    sent = {}
    for t, src, ln, kind, vid, stamp, *_ in up:
        if kind == 'sample' and stamp:
            sent.setdefault((vid, stamp), (t, src))
    # Deliveries of samples: (src, dst) -> list of (t, stamp_s, t_up)
    deliv = defaultdict(list)
    for t, dst, src, ln, kind, vid, stamp, *_ in down:
        if kind == 'sample' and stamp and (vid, stamp) in sent:
            deliv[(src, dst)].append((t, int(stamp) / 1e9, sent[(vid, stamp)][0], stamp))
    sent_by = defaultdict(list)  # src -> [(t_up, stamp)]
    for (vid, stamp), (t, src) in sent.items():
        sent_by[src].append((t, stamp))
    senders = sorted(sent_by)
    # Samples each sender's pfsd published (Status v2v_published, cumulative, every 0.5 s).
    published, accepted = {}, {}
    for v in vehicles:
        path = os.path.join(run_dir, f'status-v{v["index"]}.jsonl')
        if not os.path.exists(path):
            continue
        pts = []
        for line in open(path):
            try:
                j = json.loads(line)
                pts.append((j['stamp_ns'] / 1e9, j['v2v_published']))
            except (ValueError, KeyError):
                pass
        published[v['index']] = sorted(pts)
        acc = []
        for line in open(path):
            try:
                j = json.loads(line)
                n_acc = next(x['accepted'] for x in j['inputs'] if x['topic'] == 'rt/pfs/v2v')
                acc.append((j['stamp_ns'] / 1e9, n_acc))
            except (ValueError, KeyError, StopIteration):
                pass
        accepted[v['index']] = sorted(acc)

    def published_in(i, w0, w1, series=published):
        pts = series.get(i)
        if not pts or pts[0][0] > w0 + 1.0 or pts[-1][0] < w1 - 1.0:
            return None

        def at(t):
            if t <= pts[0][0]:
                return pts[0][1]
            for (t0, c0), (t1, c1) in zip(pts, pts[1:]):
                if t0 <= t <= t1:
                    return c0 + (c1 - c0) * (t - t0) / (t1 - t0) if t1 > t0 else c1
            return pts[-1][1]
        return at(w1) - at(w0)
    pair_rows, veh_rows, link_rows = [], [], []
    summary = {'name': meta['name'], 'vehicles': n, 'senders': sum(1 for v in vehicles if v['sends']),
               'windows': {}}
    for wname, w0, w1 in windows(meta):
        dur = w1 - w0
        agg_sent = agg_deliv = agg_pub = agg_deliv_pub = 0
        agg_lat, agg_aoi, agg_link = [], [], []
        for a in senders:
            sent_w = {s for t, s in sent_by[a] if w0 <= t < w1}
            for b in range(n):
                if b == a:
                    continue
                dl = deliv.get((a, b), [])
                got = [d for d in dl if d[3] in sent_w]
                lat = [d[0] - d[1] for d in got]
                link_lat = [d[0] - d[2] for d in got]
                # AoI every 100 ms through the window.
                dl_sorted = sorted(dl)
                aoi = []
                newest = None
                j = 0
                k = 0
                while True:
                    tick = w0 + 0.1 * k
                    if tick >= w1:
                        break
                    while j < len(dl_sorted) and dl_sorted[j][0] <= tick:
                        newest = dl_sorted[j][1] if newest is None else max(newest, dl_sorted[j][1])
                        j += 1
                    if newest is not None:
                        aoi.append(tick - newest)
                    k += 1
                pub = published_in(a, w0, w1)
                link_ratio = len(got) / len(sent_w) if sent_w else float('nan')
                ratio = len(got) / pub if pub else float('nan')
                if pub is not None:  # a sender whose Status does not cover the window: not counted
                    agg_pub += pub
                    agg_deliv_pub += len(got)
                agg_sent += len(sent_w)
                agg_deliv += len(got)
                agg_lat += lat
                agg_link += link_lat
                agg_aoi += aoi
                pair_rows.append({'window': wname, 'sender': a, 'receiver': b,
                                  'published': '' if pub is None else round(pub), 'sent': len(sent_w),
                                  'delivered': len(got), 'delivery_ratio': ratio, 'link_delivery_ratio': link_ratio,
                                  'latency_p50_ms': pct(lat, .5) * 1e3, 'latency_p99_ms': pct(lat, .99) * 1e3,
                                  'link_latency_p50_ms': pct(link_lat, .5) * 1e3,
                                  'link_latency_p99_ms': pct(link_lat, .99) * 1e3,
                                  'aoi_mean_ms': mean(aoi) * 1e3, 'aoi_p99_ms': pct(aoi, .99) * 1e3,
                                  'aoi_max_ms': max(aoi) * 1e3 if aoi else float('nan'),
                                  'aoi_samples': len(aoi)})
        # What each receiver's pfsd accepted against what the others published (Status).
        app_acc = app_exp = 0
        for b in range(n):
            got_b = published_in(b, w0, w1, accepted)
            exp_b = [published_in(a, w0, w1) for a in senders if a != b]
            if got_b is None or any(x is None for x in exp_b):
                continue
            app_acc += got_b
            app_exp += sum(exp_b)
        # Per vehicle (and the discovery server's port): bytes on its link, by direction and kind.
        for p in range(n_ports):
            row = {'window': wname, 'vehicle': port_name[p]}
            for direction, rows, col in (('tx', up, 1), ('rx', down, 1)):
                by = defaultdict(int)
                for r in rows:
                    if r[col] == p and w0 <= r[0] < w1:
                        kind = r[3] if direction == 'tx' else r[4]
                        by[kind] += r[2] if direction == 'tx' else r[3]
                for kind in KINDS:
                    row[f'{direction}_{kind}_Bps'] = by[kind] / dur
            link_rows.append(row)
        summary['windows'][wname] = {
            'duration_s': dur, 'published': round(agg_pub), 'sent': agg_sent, 'delivered': agg_deliv,
            'delivery_ratio': agg_deliv_pub / agg_pub if agg_pub else float('nan'),
            'link_delivery_ratio': agg_deliv / agg_sent if agg_sent else float('nan'),
            'app_delivery_ratio': app_acc / app_exp if app_exp else float('nan'),
            'latency_p50_ms': pct(agg_lat, .5) * 1e3, 'latency_p99_ms': pct(agg_lat, .99) * 1e3,
            'link_latency_p50_ms': pct(agg_link, .5) * 1e3, 'link_latency_p99_ms': pct(agg_link, .99) * 1e3,
            'aoi_mean_ms': mean(agg_aoi) * 1e3, 'aoi_p99_ms': pct(agg_aoi, .99) * 1e3,
            'aoi_max_ms': max(agg_aoi) * 1e3 if agg_aoi else float('nan'),
            'tx_Bps_per_vehicle': {k: mean([r[f'tx_{k}_Bps'] for r in link_rows if r['window'] == wname and r['vehicle'] != 'ds']) for k in KINDS},
            'rx_Bps_per_vehicle': {k: mean([r[f'rx_{k}_Bps'] for r in link_rows if r['window'] == wname and r['vehicle'] != 'ds']) for k in KINDS},
        }
    # Discovery bytes from the first pfsd's start to the end (the start-up burst included).
    t_first = min(meta['pfsd_start'].values())
    whole = meta['t_end'] - t_first
    disc_tx = defaultdict(int)
    for t, src, ln, kind, *_ in up:
        if kind == 'discovery' and t >= t_first:
            disc_tx[src] += ln
    summary['discovery_tx_Bps_per_vehicle_whole_run'] = mean([disc_tx[p] / whole for p in range(n)])
    if n_ports > n:
        summary['discovery_server_tx_Bps'] = disc_tx[n] / whole
    # Time to full discovery.
    prefixes = defaultdict(set)
    for t, src, ln, kind, vid, stamp, prefix, *_ in up:
        if prefix and src < n:
            prefixes[src].add(prefix)
    owner = {pre: p for p, ps in prefixes.items() for pre in ps}
    first_pub, first_sub = {}, {}
    has_pub, has_sub = set(), set()
    for t, dst, src, ln, kind, vid, stamp, sedp, ep in down:
        if not sedp or ep not in owner:
            continue
        who = owner[ep]
        (has_pub if sedp == 'pub' else has_sub).add(who)
        d = first_pub if sedp == 'pub' else first_sub
        if (who, dst) not in d or t < d[(who, dst)]:
            d[(who, dst)] = t
    start = meta['last_pfsd_start']
    pair_disc = {}
    for a in range(n):
        if a not in has_pub or not vehicles[a]['sends']:
            continue
        for b in range(n):
            if b == a or b not in has_sub:
                continue
            tp, ts = first_pub.get((a, b)), first_sub.get((b, a))
            pair_disc[(a, b)] = (max(tp, ts) - start) if tp and ts else None
    expected = sum(1 for a in range(n) if vehicles[a]['sends']) * (n - 1)
    done = [v for v in pair_disc.values() if v is not None]
    summary['discovered_pairs'] = len(done)
    summary['expected_pairs'] = expected
    summary['full_discovery_s'] = max(done) if len(done) == expected and done else None
    for r in pair_rows:
        d = pair_disc.get((r['sender'], r['receiver']))
        r['discovered_s'] = '' if d is None else round(d, 3)
    # CPU and memory of each pfsd.
    cpu = defaultdict(list)
    with open(os.path.join(run_dir, 'cpu.csv')) as f:
        for r in csv.DictReader(f):
            cpu[int(r['vehicle'])].append((float(r['t']), float(r['cpu_s']), int(r['rss_kb'])))
    heard = {}
    for v in vehicles:
        i = v['index']
        try:
            for line in open(os.path.join(run_dir, f'pfsd-v{i}.log')):
                if 'V2V heard: received' in line:
                    heard[i] = int(line.split('V2V heard: received')[1].split(',')[0].strip())
        except OSError:
            pass
    tbf = {}
    for k, qd in (meta.get('tbf') or {}).items():
        for q in qd:
            if q.get('kind') == 'tbf':
                tbf[int(k)] = q.get('drops', 0)
    for v in vehicles:
        i = v['index']
        s = [x for x in cpu[i] if meta['t_measure'] <= x[0] <= meta['t_end']]
        cpu_pct = ((s[-1][1] - s[0][1]) / (s[-1][0] - s[0][0]) * 100) if len(s) > 1 else float('nan')
        rows_all = [r for r in pair_rows if r['window'] == 'all']
        rx = [r for r in rows_all if r['receiver'] == i]
        delivered_to = sum(1 for (a, b), dl in deliv.items() if b == i for _ in dl)
        veh_rows.append({'vehicle': i, 'vehicle_id': v['vehicle_id'], 'sends': int(v['sends']),
                         'scene': v['scene'] if v['sends'] else '',
                         'samples_published': published_in(i, meta['t_measure'], meta['t_end']) or '',
                         'samples_sent': len([1 for t, s_ in sent_by.get(i, []) if meta['t_measure'] <= t < meta['t_end']]),
                         'delivery_ratio_in': (sum(r['delivered'] for r in rx) / sum(r['sent'] for r in rx)) if sum(r['sent'] for r in rx) else float('nan'),
                         'app_delivery_ratio_in': _ratio(published_in(i, meta['t_measure'], meta['t_end'], accepted),
                                                         [published_in(a, meta['t_measure'], meta['t_end']) for a in senders if a != i]),
                         'aoi_mean_ms_in': mean([r['aoi_mean_ms'] for r in rx if r['aoi_samples']]),
                         'aoi_p99_ms_in': max([r['aoi_p99_ms'] for r in rx if r['aoi_samples']], default=float('nan')),
                         'samples_delivered_whole_run': delivered_to, 'pfsd_heard': heard.get(i, ''),
                         'tbf_drops': tbf.get(i, ''), 'sim_speed': _sim_speed(run_dir, i),
                         'cpu_pct': cpu_pct, 'rss_max_mb': max((x[2] for x in s), default=0) / 1024.0})
    ch = [x for x in cpu[-1] if meta['t_measure'] <= x[0] <= meta['t_end']]
    summary['channel_cpu_pct'] = ((ch[-1][1] - ch[0][1]) / (ch[-1][0] - ch[0][0]) * 100) if len(ch) > 1 else float('nan')
    summary['loadavg_end'] = meta.get('loadavg_end')
    summary['cpu_pct_mean'] = mean([r['cpu_pct'] for r in veh_rows if not math.isnan(r['cpu_pct'])])
    summary['rss_max_mb'] = max((r['rss_max_mb'] for r in veh_rows), default=0)
    summary['tbf_drops'] = sum(r['tbf_drops'] or 0 for r in veh_rows)
    summary['channel_queue_drops'] = len(qdrop)
    # The link counters (veth), as a check of the channel's own accounting (bytes incl. Ethernet).
    vc = {}
    for l in meta.get('veth_counters') or []:
        if l.get('ifname', '').startswith('p'):
            st = l.get('stats64', {})
            vc[l['ifname']] = {'rx_bytes': st.get('rx', {}).get('bytes'), 'tx_bytes': st.get('tx', {}).get('bytes')}
    summary['veth_counters'] = vc
    # The channel's own count of the whole run (IP bytes + 14 of Ethernet a frame) against them.
    t_read = meta.get('t_counters', float('inf'))  # frames after the counters were read: not counted
    eth_up, eth_down = defaultdict(int), defaultdict(int)
    for r in up:
        if r[0] <= t_read:
            eth_up[r[1]] += r[2] + 14
    for r in down:
        if r[0] <= t_read:
            eth_down[r[1]] += r[3] + 14
    worst = 0.0
    for k in range(n_ports):
        c = vc.get(f'p{k}')
        if not c or not c['rx_bytes'] or not c['tx_bytes']:
            continue
        worst = max(worst, abs(eth_up[k] / c['rx_bytes'] - 1), abs(eth_down[k] / c['tx_bytes'] - 1))
    summary['veth_vs_channel_max_diff'] = worst if vc else float('nan')
    # AoI timeline of one pair (the file's report.timeline_pair, else the first out-of-range
    # vehicle as receiver of vehicle 0 or 1).
    tp = meta['config']['report'].get('timeline_pair')
    if tp is None:
        oor = [s['vehicle'] for s in meta['config']['schedule'] if s.get('out_of_range')]
        if oor:
            recv = oor[0]
            tp = [0 if recv != 0 else 1, recv]
        elif senders:
            tp = [senders[0], 1 if senders[0] != 1 else 0]
    timeline = []
    if tp:
        a, b = tp
        dl = sorted(deliv.get((a, b), []))
        newest, j, k = None, 0, 0
        while True:
            tick = meta['t_measure'] + 0.1 * k
            if tick >= meta['t_end']:
                break
            while j < len(dl) and dl[j][0] <= tick:
                newest = dl[j][1] if newest is None else max(newest, dl[j][1])
                j += 1
            timeline.append({'t_s': round(tick - meta['t_measure'], 3),
                             'aoi_ms': '' if newest is None else round((tick - newest) * 1e3, 1)})
            k += 1
        summary['timeline_pair'] = tp
    summary['events'] = [{'t_s': round(t - meta['t_measure'], 3), 'vehicle': p, **e} for t, p, e in events
                         if 'phase' not in e]
    summary['leftover_namespaces'] = meta.get('leftover_namespaces', [])
    _write_csv(os.path.join(run_dir, 'pairs.csv'), pair_rows)
    _write_csv(os.path.join(run_dir, 'vehicles.csv'), veh_rows)
    _write_csv(os.path.join(run_dir, 'links.csv'), link_rows)
    _write_csv(os.path.join(run_dir, 'aoi_timeline.csv'), timeline)
    json.dump(summary, open(os.path.join(run_dir, 'summary.json'), 'w'), indent=1, default=_nan)
    return summary


def _ratio(num, dens):
    if num is None or not dens or any(d is None for d in dens) or not sum(dens):
        return float('nan')
    return num / sum(dens)


def _sim_speed(run_dir, i):
    """pfs sim's own speed over real time (its last progress line, x1.00 = kept up)."""
    try:
        last = ''
        for line in open(os.path.join(run_dir, f'sim-v{i}.log')):
            if '(x' in line:
                last = line
        return float(last.split('(x')[1].split(')')[0]) if last else ''
    except (OSError, ValueError, IndexError):
        return ''


def _nan(x):
    return None


def _fmt(v):
    if isinstance(v, float):
        return '' if math.isnan(v) else ('%.4g' % v)
    return v


def _write_csv(path, rows):
    with open(path, 'w', newline='') as f:
        if not rows:
            return
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({k: _fmt(v) for k, v in r.items()})
