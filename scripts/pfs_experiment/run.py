"""One experiment run: namespaces, links, processes, measurement, and the removal of all of it.

Layout (every name carries the run's tag, so that runs side by side never meet):
  pfsx-TAG-ch   the radio channel: one veth end per vehicle (p0, p1, ...), no address; the
                channel process (channel.py) forwards frames between them
  pfsx-TAG-vI   vehicle I: lo (its in-vehicle DDS domain, loopback only) and `radio` (its end of
                the veth pair, 10.213.0.I+1/24, tc tbf: the vehicle's transmit rate and queue);
                pfsd, and `pfs sim SCENE` unless the vehicle only receives
  pfsx-TAG-ds   (discovery: server) Fast DDS's discovery server on the channel, 10.213.0.254
Everything is removed when the run ends, on an exception, SIGINT or SIGTERM: processes first (by
their process group ids), then the namespaces (their veths and qdiscs go with them).
"""
import ctypes
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import time

import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
NS_PREFIX = 'pfsx-'
SUBNET = '10.213.0.'
DS_ADDR = SUBNET + '254'
DS_PORT = 11811
DS_PREFIX = '44.53.00.5f.45.50.52.4f.53.49.4d.41'  # Fast DDS's default server guid prefix (id 0)

_libc = ctypes.CDLL(None, use_errno=True)

# Set by the runner's SIGINT / SIGTERM / SIGHUP handler, which also raises KeyboardInterrupt; a
# KeyboardInterrupt raised while Python runs a finaliser is lost ("Exception ignored"), so the
# loops below look at this too.
STOP = []


def check_stop():
    if STOP:
        raise KeyboardInterrupt


def _die_with_parent():
    # A child outlives nothing: when the runner dies (even by SIGKILL) its children get SIGKILL.
    _libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    os.setpgid(0, 0)


def sh(*args, check=True, quiet=False):
    r = subprocess.run(list(args), capture_output=True, text=True)
    if check and r.returncode != 0:
        raise RuntimeError(f'{" ".join(args)}: {r.stderr.strip() or r.stdout.strip()}')
    return r.stdout


def have_netns():
    if os.geteuid() != 0:
        return False
    probe = f'{NS_PREFIX}probe-{os.getpid()}'
    if subprocess.run(['ip', 'netns', 'add', probe], capture_output=True).returncode != 0:
        return False
    subprocess.run(['ip', 'netns', 'del', probe], capture_output=True)
    return True


def our_namespaces(tag):
    out = sh('ip', 'netns', 'list', check=False)
    return [l.split()[0] for l in out.splitlines() if l.startswith(f'{NS_PREFIX}{tag}-')]


class Run:
    def __init__(self, cfg, out_dir, pfsd, pfs, src_dir, tag=None, log=print):
        self.cfg = cfg
        self.out = out_dir
        self.pfsd = pfsd
        self.pfs = pfs
        self.src = src_dir
        self.tag = tag or '%04x%02x' % (os.getpid() & 0xFFFF, random.randrange(256))
        self.log = log
        self.procs = []  # (name, Popen)
        self.namespaces = []
        self.n = cfg['vehicles']['count']
        self.ch = f'{NS_PREFIX}{self.tag}-ch'
        self.meta = {'tag': self.tag, 'name': cfg['name'], 'config': cfg}

    # --- set-up -------------------------------------------------------------------------------
    def vns(self, i):
        return f'{NS_PREFIX}{self.tag}-v{i}'

    def vehicle(self, i):
        v = self.cfg['vehicles']
        o = v['per_vehicle'].get(i, {})
        link = dict(self.cfg['link'])
        link.update(o.get('link', {}))
        return {
            'index': i,
            'vehicle_id': v['first_id'] + i,
            'scene': o.get('scene', v['scene']),
            'sim_args': [str(a) for a in o.get('sim_args', v['sim_args'])],
            'pfsd': _deep(v['pfsd'], o.get('pfsd', {})),
            'sends': not o.get('receive_only', i >= v['senders']),
            'link': link,
            'address': f'{SUBNET}{i + 1}',
        }

    def add_ns(self, name):
        sh('ip', 'netns', 'add', name)
        self.namespaces.append(name)
        sh('ip', '-n', name, 'link', 'set', 'lo', 'up')
        # No IPv6 on the links: its neighbour discovery would only add "other" traffic.
        sh('ip', 'netns', 'exec', name, 'sysctl', '-qw', 'net.ipv6.conf.all.disable_ipv6=1', check=False)
        sh('ip', 'netns', 'exec', name, 'sysctl', '-qw', 'net.ipv6.conf.default.disable_ipv6=1', check=False)

    def setup_links(self):
        self.add_ns(self.ch)
        self.ports = []
        ends = [(self.vns(i), f'{SUBNET}{i + 1}', self.vehicle(i)['link']) for i in range(self.n)]
        if self.cfg['discovery'] == 'server':
            self.ds_ns = f'{NS_PREFIX}{self.tag}-ds'
            # The server is infrastructure (a road-side unit): the channel's loss and delay, its
            # own transmit rate (discovery_server.rate_bytes_per_s, default none).
            ds_link = dict(self.cfg['link'])
            ds_link['rate_bytes_per_s'] = self.cfg['discovery_server']['rate_bytes_per_s']
            ends.append((self.ds_ns, DS_ADDR, ds_link))
        for k, (ns, addr, link) in enumerate(ends):
            self.add_ns(ns)
            sh('ip', 'link', 'add', 'radio', 'netns', ns, 'type', 'veth', 'peer', 'name', f'p{k}', 'netns', self.ch)
            sh('ip', '-n', ns, 'addr', 'add', f'{addr}/24', 'dev', 'radio')
            sh('ip', '-n', ns, 'link', 'set', 'radio', 'up')
            sh('ip', '-n', ns, 'route', 'add', '224.0.0.0/4', 'dev', 'radio')
            sh('ip', '-n', self.ch, 'link', 'set', f'p{k}', 'promisc', 'on', 'up')
            rate = link['rate_bytes_per_s']
            if rate > 0:
                # The vehicle's transmit budget: tbf at the rate, a queue of queue_bytes behind it.
                sh('tc', '-n', ns, 'qdisc', 'add', 'dev', 'radio', 'root', 'tbf',
                   'rate', f'{int(rate * 8)}bit', 'burst', str(link['burst_bytes']), 'limit', str(link['queue_bytes']))
            self.ports.append({'name': f'p{k}', 'ns': ns, 'loss_pct': link['loss_pct'],
                               'tx_loss_pct': link['tx_loss_pct'], 'delay_ms': link['delay_ms'],
                               'jitter_ms': link['jitter_ms']})

    def channel_events(self, t_measure):
        ev = []
        t = t_measure
        for ph in self.cfg['phases']:
            for k in range(self.n):
                e = {'at': t, 'port': k, 'phase': ph['name']}
                e.update({key: ph[key] for key in ('loss_pct', 'tx_loss_pct', 'delay_ms', 'jitter_ms') if key in ph})
                ev.append(e)
            t += ph['duration_s']
        for s in self.cfg['schedule']:
            e = {'at': t_measure + s['at_s'], 'port': s['vehicle']}
            if 'out_of_range' in s:
                base = self.vehicle(s['vehicle'])['link']
                e['loss_pct'] = 100.0 if s['out_of_range'] else base['loss_pct']
                e['tx_loss_pct'] = 100.0 if s['out_of_range'] else base['tx_loss_pct']
                e['out_of_range'] = s['out_of_range']
            e.update({k: s[k] for k in ('loss_pct', 'tx_loss_pct', 'delay_ms', 'jitter_ms') if k in s})
            ev.append(e)
        return ev

    def qos_file(self):
        qos = os.path.join(self.src, 'config', 'qos', 'pfsd_qos.xml')
        if self.cfg['discovery'] != 'server':
            return qos, None
        # The V2V participant as a client of the discovery server on the channel.
        xml = open(qos).read()
        client = f'''
    <participant profile_name="pfsx.v2v_client">
      <rtps>
        <name>pfsd.v2v</name>
        <builtin>
          <discovery_config>
            <discoveryProtocol>CLIENT</discoveryProtocol>
            <discoveryServersList>
              <RemoteServer prefix="{DS_PREFIX}">
                <metatrafficUnicastLocatorList>
                  <locator><udpv4><address>{DS_ADDR}</address><port>{DS_PORT}</port></udpv4></locator>
                </metatrafficUnicastLocatorList>
              </RemoteServer>
            </discoveryServersList>
          </discovery_config>
        </builtin>
        <userTransports>
          <transport_id>pfsd.v2v_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
'''
        marker = '<participant profile_name="pfsd.v2v_participant">'
        if marker not in xml:
            raise RuntimeError(f'{qos}: no {marker}: cannot derive the discovery-server client profile')
        xml = xml.replace(marker, client + '    ' + marker, 1)
        path = os.path.join(self.out, 'qos-discovery-client.xml')
        open(path, 'w').write(xml)
        return path, 'pfsx.v2v_client'

    def pfsd_config(self, v, qos, profile):
        c = {
            'service': {'domain_id': self.cfg['domains']['service'], 'transport': 'loopback',
                        'vehicle_id': v['vehicle_id'], 'status_period_s': 0.5, 'qos_file': qos},
            'pipeline': {'check_future_stamps': False},
            'v2v': {'domain_id': self.cfg['domains']['v2v'], 'interfaces': 'radio', 'max_rate_hz': 10},
        }
        if profile:
            c['v2v']['participant_profile'] = profile
        return _deep(c, v['pfsd'])

    def spawn(self, name, ns, argv, stdout=None):
        check_stop()
        out = open(stdout or os.path.join(self.out, f'{name}.log'), 'w')
        p = subprocess.Popen(['ip', 'netns', 'exec', ns] + argv, stdout=out, stderr=subprocess.STDOUT,
                             preexec_fn=_die_with_parent)
        self.procs.append((name, p))
        return p

    # --- the run ------------------------------------------------------------------------------
    def execute(self):
        cfg = self.cfg
        os.makedirs(self.out, exist_ok=True)
        self.setup_links()
        qos, profile = self.qos_file()
        vehicles = [self.vehicle(i) for i in range(self.n)]
        t0 = time.time()
        t_measure = t0 + 1.0 + cfg['warmup_s']  # 1 s for the channel and processes to start
        t_end = t_measure + cfg['duration_s']
        adaptive = cfg['warmup_until_heard_s'] > 0
        start_file = os.path.join(self.out, 'measure_start')
        if os.path.exists(start_file):
            os.unlink(start_file)
        chan_cfg = {'ports': [{k: p[k] for k in ('name', 'loss_pct', 'tx_loss_pct', 'delay_ms', 'jitter_ms')} for p in self.ports],
                    'events': self.channel_events(0.0), 'start_file': start_file, 'seed': cfg['seed'],
                    'channel_rate_bytes_per_s': cfg['channel']['rate_bytes_per_s'],
                    'channel_queue_bytes': cfg['channel']['queue_bytes']}
        json.dump(chan_cfg, open(os.path.join(self.out, 'channel.json'), 'w'), indent=1)
        ready = os.path.join(self.out, 'channel.ready')
        self.spawn('channel', self.ch, [sys.executable, os.path.join(HERE, 'channel.py'),
                                        os.path.join(self.out, 'channel.json'),
                                        os.path.join(self.out, 'channel.csv'), ready])
        deadline = time.time() + 10
        while not os.path.exists(ready):
            check_stop()
            if time.time() > deadline or self.procs[-1][1].poll() is not None:
                raise RuntimeError('the channel process did not start: ' + open(os.path.join(self.out, 'channel.log')).read()[-2000:])
            time.sleep(0.02)
        if cfg['discovery'] == 'server':
            self.spawn('discovery-server', self.ds_ns, ['fast-discovery-server', '-i', '0', '-l', DS_ADDR, '-p', str(DS_PORT)])
            time.sleep(0.3)
        pfsd_pids = {}
        starts = {}
        for v in vehicles:
            path = os.path.join(self.out, f'pfsd-v{v["index"]}.yaml')
            yaml.safe_dump(self.pfsd_config(v, qos, profile), open(path, 'w'), sort_keys=False)
            starts[v['index']] = time.time()
            p = self.spawn(f'pfsd-v{v["index"]}', self.vns(v['index']), [self.pfsd, '--config', path])
            pfsd_pids[v['index']] = p.pid
        # What each pfsd published and accepted (its Status, on the vehicle's own loopback): the
        # samples a sender's own tbf queue dropped never reach the link, so the link cannot count
        # them, and a sample reaching a receiver whose DDS has not matched its writer yet is
        # dropped there unseen.
        for v in vehicles:
            if True:  # every vehicle: its Status also counts the samples its pfsd accepted
                self.spawn(f'status-v{v["index"]}', self.vns(v['index']),
                           [self.pfs, 'echo', 'rt/pfs/status', '--domain', str(cfg['domains']['service']),
                            '--transport', 'loopback'], stdout=os.path.join(self.out, f'status-v{v["index"]}.jsonl'))
        if not adaptive:
            open(start_file, 'w').write('%.6f' % t_measure)
        sim_s = t_end - time.time() + 1.0 + cfg['warmup_until_heard_s']
        for v in vehicles:
            if not v['sends']:
                continue
            args = [a.replace('{index}', str(v['index'])).replace('{vehicle_id}', str(v['vehicle_id'])) for a in v['sim_args']]
            self.spawn(f'sim-v{v["index"]}', self.vns(v['index']),
                       [self.pfs, 'sim', v['scene'], '--duration', '%.1f' % sim_s, '--domain',
                        str(cfg['domains']['service']), '--transport', 'loopback', '--seed',
                        str(cfg['seed'] + v['index'])] + args)
        if adaptive:
            # Measure once every pfsd has accepted a sample of another vehicle and every sender has
            # published (a slow start: a sanitizer build, a loaded machine), at least warmup_s.
            t_heard = self.wait_until_heard(vehicles, t0 + 1.0 + cfg['warmup_s'] + cfg['warmup_until_heard_s'])
            self.meta['warmup_heard'] = t_heard is not None
            t_measure = max(t_measure, (t_heard or time.time()) + 1.0)
            t_end = t_measure + cfg['duration_s']
            open(start_file, 'w').write('%.6f' % t_measure)
        self.meta.update({'t0': t0, 't_measure': t_measure, 't_end': t_end, 'pfsd_start': starts,
                          'last_pfsd_start': max(starts.values()), 'vehicles': vehicles,
                          'ports': self.ports})
        self.log(f'  {self.n} vehicles ({sum(v["sends"] for v in vehicles)} sending), tag {self.tag}; '
                 f'measuring {cfg["duration_s"]:.0f} s after {cfg["warmup_s"]:.0f} s of warm-up')
        # CPU and memory of each pfsd from /proc, twice a second.
        tck = os.sysconf('SC_CLK_TCK')
        cpu = open(os.path.join(self.out, 'cpu.csv'), 'w')
        cpu.write('t,vehicle,cpu_s,rss_kb\n')
        while time.time() < t_end:
            check_stop()
            now = time.time()
            for i, pid in pfsd_pids.items():
                try:
                    st = open(f'/proc/{pid}/stat').read().rsplit(')', 1)[1].split()
                    rss = next(int(l.split()[1]) for l in open(f'/proc/{pid}/status') if l.startswith('VmRSS:'))
                    cpu.write('%.3f,%d,%.3f,%d\n' % (now, i, (int(st[11]) + int(st[12])) / tck, rss))
                except (OSError, StopIteration, IndexError):
                    pass
            chan = self.procs[0][1].pid
            try:
                st = open(f'/proc/{chan}/stat').read().rsplit(')', 1)[1].split()
                cpu.write('%.3f,-1,%.3f,0\n' % (now, (int(st[11]) + int(st[12])) / tck))
            except (OSError, IndexError):
                pass
            for name, p in self.procs:
                if name.startswith(('pfsd', 'channel')) and p.poll() is not None:
                    raise RuntimeError(f'{name} exited early ({p.returncode}): see {self.out}/{name}.log')
            time.sleep(max(0.0, min(0.5, t_end - time.time())))
        cpu.close()
        # The link's own counters and the vehicles' tbf statistics, before they are removed.
        self.meta['loadavg_end'] = os.getloadavg()
        self.meta['veth_counters'] = json.loads(sh('ip', '-n', self.ch, '-s', '-j', 'link', 'show'))
        self.meta['t_counters'] = time.time()
        self.meta['tbf'] = {v['index']: json.loads(sh('tc', '-n', self.vns(v['index']), '-s', '-j', 'qdisc', 'show', 'dev', 'radio') or '[]')
                            for v in vehicles}
        self.stop_processes()

    def wait_until_heard(self, vehicles, deadline):
        senders = [v['index'] for v in vehicles if v['sends']]
        while time.time() < deadline:
            ready = True
            for v in vehicles:
                i = v['index']
                last = None
                try:
                    with open(os.path.join(self.out, f'status-v{i}.jsonl')) as f:
                        lines = f.read().splitlines()
                    last = json.loads(lines[-1]) if lines else None
                except (OSError, ValueError):
                    pass
                if last is None:
                    ready = False
                    break
                acc = next((x.get('accepted', 0) for x in last.get('inputs', []) if x.get('topic') == 'rt/pfs/v2v'), 0)
                if (v['sends'] and last.get('v2v_published', 0) == 0) or (any(s != i for s in senders) and acc == 0):
                    ready = False
                    break
            check_stop()
            if ready:
                return time.time()
            for name, p in self.procs:
                if name.startswith(('pfsd', 'channel')) and p.poll() is not None:
                    raise RuntimeError(f'{name} exited early ({p.returncode}): see {self.out}/{name}.log')
            time.sleep(0.2)
        return None

    def stop_processes(self):
        # Senders first, then pfsd (it logs what it heard when it stops), the channel last.
        order = sorted(self.procs, key=lambda np: (np[0].startswith('channel'), np[0].startswith('pfsd'),
                                                   np[0].startswith('status')))
        for name, p in order:
            if p.poll() is None:
                try:
                    os.killpg(p.pid, signal.SIGTERM)
                except ProcessLookupError:
                    pass
        for name, p in order:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                try:
                    os.killpg(p.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                p.wait()
        self.procs = []

    def cleanup(self):
        # A second Ctrl-C must not cut the removal short.
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
        try:
            return self._cleanup()
        finally:
            signal.signal(signal.SIGINT, previous)

    def _cleanup(self):
        self.stop_processes()
        for ns in reversed(self.namespaces):
            subprocess.run(['ip', 'netns', 'del', ns], capture_output=True)
        self.namespaces = []
        left = our_namespaces(self.tag)
        self.meta['leftover_namespaces'] = left
        return left


def _deep(a, b):
    out = dict(a)
    for k, v in b.items():
        out[k] = _deep(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out
