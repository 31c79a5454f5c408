"""The results a reader looks at: report.md and PNG plots (matplotlib; without it the CSV files
and the report are still written, and the report says the plots are missing)."""
import csv
import json
import math
import os

try:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
except ImportError:  # python3-matplotlib (scripts/install-deps)
    plt = None


def f(v, fmt='%.1f'):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return '–'
    return fmt % v


def _timeline_plot(run_dir, s, path):
    rows = list(csv.DictReader(open(os.path.join(run_dir, 'aoi_timeline.csv'))))
    if not rows or plt is None:
        return False
    t = [float(r['t_s']) for r in rows if r['aoi_ms']]
    a = [float(r['aoi_ms']) for r in rows if r['aoi_ms']]
    fig, ax = plt.subplots(figsize=(6, 2.6), dpi=80)
    ax.plot(t, a, lw=1)
    for e in s.get('events', []):
        if 'out_of_range' in e:
            ax.axvline(e['t_s'], color='r' if e['out_of_range'] else 'g', ls='--', lw=0.8)
    ax.set_xlabel('time after warm-up [s]')
    ax.set_ylabel('AoI [ms]')
    ax.set_yscale('log')
    ax.set_title(f'{s["name"]}: age of v{s["timeline_pair"][0]}\'s newest map at v{s["timeline_pair"][1]}', fontsize=9)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return True


def run_report(run_dir, s):
    lines = [f'# {s["name"]}', '',
             'Simulated vehicles (pfs sim) on veth links through a user-space radio channel on one '
             'machine: not a real radio (docs/experiments.md).', '',
             f'{s["vehicles"]} vehicles, {s["senders"]} sending; full discovery '
             f'{f(s["full_discovery_s"], "%.2f")} s ({s["discovered_pairs"]}/{s["expected_pairs"]} pairs); '
             f'pfsd CPU {f(s["cpu_pct_mean"])} % of a core (mean), RSS max {f(s["rss_max_mb"])} MB; '
             f'channel process CPU {f(s["channel_cpu_pct"])} %, load average at the end {s.get("loadavg_end") and "%.1f" % s["loadavg_end"][0]}; '
             f'tbf drops {s["tbf_drops"]}, channel queue drops {s["channel_queue_drops"]}.', '',
             '| window | s | published | up the links | delivered | delivery (link) | accepted by pfsd | latency p50 / p99 ms | link latency p50 / p99 ms | AoI mean / p99 / max ms | tx B/s per vehicle: samples / discovery / other |',
             '|---|---|---|---|---|---|---|---|---|---|---|']
    for name, w in s['windows'].items():
        tx = w['tx_Bps_per_vehicle']
        lines.append(f'| {name} | {w["duration_s"]:.0f} | {w["published"]} | {w["sent"]} | {w["delivered"]} | '
                     f'{f(w["delivery_ratio"], "%.3f")} ({f(w["link_delivery_ratio"], "%.3f")}) | {f(w["app_delivery_ratio"], "%.3f")} | '
                     f'{f(w["latency_p50_ms"])} / {f(w["latency_p99_ms"])} | {f(w["link_latency_p50_ms"])} / {f(w["link_latency_p99_ms"])} | {f(w["aoi_mean_ms"], "%.0f")} / '
                     f'{f(w["aoi_p99_ms"], "%.0f")} / {f(w["aoi_max_ms"], "%.0f")} | '
                     f'{f(tx["sample"], "%.0f")} / {f(tx["discovery"], "%.0f")} / {f(tx["other"], "%.0f")} |')
    lines += ['', f'Discovery, whole run (start-up included): {f(s["discovery_tx_Bps_per_vehicle_whole_run"], "%.0f")} B/s sent per vehicle.', '',
              'Per pair: pairs.csv; per vehicle: vehicles.csv; per link and direction: links.csv; '
              'AoI timeline: aoi_timeline.csv; the channel\'s frame log: channel.csv.']
    if _timeline_plot(run_dir, s, os.path.join(run_dir, 'aoi_timeline.png')):
        lines += ['', '![AoI timeline](aoi_timeline.png)']
    elif plt is None:
        lines += ['', '(no plots: python3-matplotlib is not installed)']
    open(os.path.join(run_dir, 'report.md'), 'w').write('\n'.join(lines) + '\n')


def matrix_report(out, name, summaries):
    rows = []
    for s in summaries:
        w = s['windows']['all']
        p = s['point']
        rows.append({'run': s['name'].split('/', 1)[1], 'vehicles': s['vehicles'], 'senders': s['senders'],
                     'loss_pct': s['config']['link']['loss_pct'], 'discovery': s['config']['discovery'],
                     'channel_rate_Bps': s['config']['channel']['rate_bytes_per_s'],
                     'delivery_ratio': w['delivery_ratio'], 'link_delivery_ratio': w['link_delivery_ratio'],
                     'app_delivery_ratio': w.get('app_delivery_ratio', float('nan')),
                     'latency_p50_ms': w['latency_p50_ms'],
                     'latency_p99_ms': w['latency_p99_ms'], 'link_latency_p50_ms': w['link_latency_p50_ms'],
                     'link_latency_p99_ms': w['link_latency_p99_ms'], 'aoi_mean_ms': w['aoi_mean_ms'],
                     'aoi_p99_ms': w['aoi_p99_ms'], 'aoi_max_ms': w['aoi_max_ms'],
                     'tx_sample_Bps': w['tx_Bps_per_vehicle']['sample'],
                     'tx_discovery_Bps': w['tx_Bps_per_vehicle']['discovery'],
                     'tx_other_Bps': w['tx_Bps_per_vehicle']['other'],
                     'rx_total_Bps': sum(w['rx_Bps_per_vehicle'].values()),
                     'discovery_Bps_whole_run': s['discovery_tx_Bps_per_vehicle_whole_run'],
                     'full_discovery_s': s['full_discovery_s'], 'cpu_pct': s['cpu_pct_mean'],
                     'rss_max_mb': s['rss_max_mb'], 'tbf_drops': s['tbf_drops'],
                     'channel_cpu_pct': s['channel_cpu_pct'], 'load1_end': (s.get('loadavg_end') or [float('nan')])[0]})
    with open(os.path.join(out, 'summary.csv'), 'w', newline='') as fh:
        wr = csv.DictWriter(fh, fieldnames=list(rows[0]))
        wr.writeheader()
        for r in rows:
            wr.writerow({k: ('%.4g' % v if isinstance(v, float) and not math.isnan(v) else ('' if isinstance(v, float) or v is None else v)) for k, v in r.items()})
    lines = [f'# {name}', '', 'Simulated vehicles on veth links through a user-space radio channel on one machine '
             '(docs/experiments.md); not a real radio.', '',
             '| run | N | senders | loss % | discovery | delivery (link) | accepted by pfsd | latency p50/p99 ms | link latency p50/p99 ms | AoI mean/p99/max ms | tx B/s samples/discovery/other | rx B/s | discovery s | pfsd CPU % | RSS MB | tbf drops | channel CPU % | load |',
             '|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|']
    for r in rows:
        lines.append(f'| {r["run"]} | {r["vehicles"]} | {r["senders"]} | {r["loss_pct"]:g} | {r["discovery"]} | '
                     f'{f(r["delivery_ratio"], "%.3f")} ({f(r["link_delivery_ratio"], "%.3f")}) | {f(r["app_delivery_ratio"], "%.3f")} | {f(r["latency_p50_ms"])}/{f(r["latency_p99_ms"])} | {f(r["link_latency_p50_ms"])}/{f(r["link_latency_p99_ms"])} | '
                     f'{f(r["aoi_mean_ms"], "%.0f")}/{f(r["aoi_p99_ms"], "%.0f")}/{f(r["aoi_max_ms"], "%.0f")} | '
                     f'{f(r["tx_sample_Bps"], "%.0f")}/{f(r["tx_discovery_Bps"], "%.0f")}/{f(r["tx_other_Bps"], "%.0f")} | '
                     f'{f(r["rx_total_Bps"], "%.0f")} | {f(r["full_discovery_s"], "%.2f")} | {f(r["cpu_pct"])} | {f(r["rss_max_mb"])} | {r["tbf_drops"]} | {f(r["channel_cpu_pct"])} | {f(r["load1_end"])} |')
    if plt is not None:
        grid = [r for r in rows if r['channel_rate_Bps'] == 0 and r['discovery'] == 'simple' and r['run'].startswith('n')]
        ns = sorted({r['vehicles'] for r in grid})
        for key, ylabel, fname in (('delivery_ratio', 'delivery ratio (dashed: pfsd accepted)', 'delivery_vs_loss.png'),
                                   ('aoi_p99_ms', 'AoI p99 [ms] (dashed: mean)', 'aoi_vs_loss.png')):
            fig, ax = plt.subplots(figsize=(5, 3.2), dpi=80)
            for n in ns:
                pts = sorted((r['loss_pct'], r[key], r['aoi_mean_ms'], r['app_delivery_ratio']) for r in grid if r['vehicles'] == n)
                line, = ax.plot([p[0] for p in pts], [p[1] for p in pts], marker='o', label=f'N={n}')
                second = 2 if key == 'aoi_p99_ms' else 3  # dashed: AoI mean / accepted by pfsd
                ax.plot([p[0] for p in pts], [p[second] for p in pts], ls='--', color=line.get_color())
            ds = sorted((r['loss_pct'], r[key], r['aoi_mean_ms'], r['app_delivery_ratio'], r['vehicles'])
                        for r in rows if r['discovery'] == 'server')
            if ds:
                ax.plot([p[0] for p in ds], [p[1] for p in ds], marker='s', ls='none', color='k',
                        label=f'N={ds[0][4]}, discovery server')
            if key == 'delivery_ratio':
                ax.plot([0, 40], [1, 0.6], color='k', lw=0.8, ls=':', label='1 - loss')
            ax.set_xlabel('loss per link [%] (10 kB/s per vehicle)')
            if key == 'aoi_p99_ms':
                ax.set_yscale('log')
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
            if ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize=7)
            fig.tight_layout()
            fig.savefig(os.path.join(out, fname))
            plt.close(fig)
            lines += ['', f'![{ylabel}]({fname})']
        zero = sorted((r for r in grid if r['loss_pct'] == 0), key=lambda r: r['vehicles'])
        if zero:
            fig, ax = plt.subplots(figsize=(5, 3.2), dpi=80)
            x = [r['vehicles'] for r in zero]
            for k, lab in (('tx_sample_Bps', 'sent: samples'), ('tx_discovery_Bps', 'sent: discovery'),
                           ('tx_other_Bps', 'sent: other'), ('rx_total_Bps', 'received: all')):
                ax.plot(x, [r[k] for r in zero], marker='o', label=lab)
            for r in rows:
                if r['vehicles'] and r['loss_pct'] == 0 and (r['discovery'] == 'server' or r['channel_rate_Bps']):
                    lab = 'discovery server' if r['discovery'] == 'server' else 'shared 6 Mbit/s'
                    ax.plot([r['vehicles']], [r['tx_discovery_Bps']], marker='s' if r['discovery'] == 'server' else '^',
                            ls='none', color='C1', label=f'sent: discovery, {lab}')
            ax.set_xlabel('vehicles N (0 % loss; lines: 10 kB/s per vehicle, SPDP)')
            ax.set_ylabel('B/s on one vehicle\'s link')
            ax.set_xscale('log', base=2)
            ax.set_yscale('log')
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
            fig.tight_layout()
            fig.savefig(os.path.join(out, 'bytes_vs_n.png'))
            plt.close(fig)
            lines += ['', '![bytes per second vs N](bytes_vs_n.png)']
    open(os.path.join(out, 'report.md'), 'w').write('\n'.join(lines) + '\n')
    json.dump(summaries, open(os.path.join(out, 'summaries.json'), 'w'), indent=1, default=lambda x: None)
