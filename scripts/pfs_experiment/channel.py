"""The radio channel of an experiment: a learning switch between the vehicles' radio links that
drops, delays and jitters each frame per receiver and can share one rate among all senders.

Runs inside the experiment's channel namespace, one raw AF_PACKET socket per port (each port is
the channel's end of one vehicle's veth pair). A frame that vehicle A sends arrives on A's port;
the channel forwards a copy to every other port (broadcast and multicast, or a unicast address
it has not learned yet) or to the one port that has the destination address. Each copy is lost
with the receiving link's current loss (a vehicle's `loss_pct`; both ends of a pair when the
sender's `tx_loss_pct` is set: out of range), else delivered after the receiver's delay plus a
uniform jitter. With a channel rate, frames are serialised through one FIFO of that rate (a
medium shared by every vehicle, as ITS-G5's 6 Mbit/s), tail-dropped beyond its queue.

This is where the experiment measures: the channel logs every frame it sees (U: up from a
vehicle, after the vehicle's own tc tbf) and every copy it delivers (D) or drops (L: loss, Q:
shared queue full), with time, ports, IP bytes and kind (rtps.classify). The kernel's netem
would do the per-link loss and delay (see docs/experiments.md: the kernel this was built on has
no sch_netem); the per-vehicle rate and queue are the kernel's tc tbf on each vehicle's radio.

  channel.py CONFIG.json LOG.csv READY_FILE
"""
import heapq
import json
import os
import random
import select
import signal
import socket
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import rtps  # noqa: E402

ETH_P_ALL = 0x0003


def main():
    cfg = json.load(open(sys.argv[1]))
    log = open(sys.argv[2], 'w', buffering=1 << 20)
    rng = random.Random(cfg.get('seed', 1))
    ports = cfg['ports']  # [{name, vehicle, loss_pct, tx_loss_pct, delay_ms, jitter_ms}]
    socks, by_fd = [], {}
    for i, p in enumerate(ports):
        s = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETH_P_ALL))
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)
        s.bind((p['name'], 0))
        s.setblocking(False)
        socks.append(s)
        by_fd[s.fileno()] = i
    state = [dict(loss=p.get('loss_pct', 0.0) / 100.0, tx_loss=p.get('tx_loss_pct', 0.0) / 100.0,
                  delay=p.get('delay_ms', 0.0) / 1000.0, jitter=p.get('jitter_ms', 0.0) / 1000.0)
             for p in ports]
    # Scheduled changes: [{at (s after the measurement starts), port index, fields...}]. The
    # runner writes the measurement's start (epoch s) into start_file once it knows it.
    rel_events = sorted(cfg.get('events', []), key=lambda e: e['at'])
    events = []
    start_file = cfg['start_file']
    next_poll = 0.0
    rate = cfg.get('channel_rate_bytes_per_s') or 0.0
    queue_limit = cfg.get('channel_queue_bytes') or 64000
    busy_until = 0.0
    mac_port = {}
    pending = []  # heap of (due, seq, port, frame)
    seq = 0
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    open(sys.argv[3], 'w').write('ready\n')
    ev_i = 0
    n = len(ports)
    while not stop:
        now = time.time()
        if not events and rel_events and now >= next_poll:
            next_poll = now + 0.05
            try:
                t_measure = float(open(start_file).read())
                events = [dict(e, at=e['at'] + t_measure) for e in rel_events]
            except (OSError, ValueError):
                pass
        while ev_i < len(events) and events[ev_i]['at'] <= now:
            e = events[ev_i]
            st = state[e['port']]
            for k, key, scale in (('loss_pct', 'loss', 0.01), ('tx_loss_pct', 'tx_loss', 0.01),
                                  ('delay_ms', 'delay', 0.001), ('jitter_ms', 'jitter', 0.001)):
                if k in e:
                    st[key] = e[k] * scale
            log.write('E,%.6f,%d,%s\n' % (now, e['port'], json.dumps(
                {k: v for k, v in e.items() if k not in ('at', 'port')}, separators=(';', ':'))))
            ev_i += 1
        while pending and pending[0][0] <= now:
            due, _, dst, frame, meta = heapq.heappop(pending)
            try:
                socks[dst].send(frame)
                log.write('D,%.6f,%d,%s\n' % (time.time(), dst, meta))
            except OSError:
                log.write('F,%.6f,%d,%s\n' % (time.time(), dst, meta))
        timeout = 0.05
        if pending:
            timeout = min(timeout, max(0.0, pending[0][0] - now))
        if ev_i < len(events):
            timeout = min(timeout, max(0.0, events[ev_i]['at'] - now))
        elif rel_events and not events:
            timeout = min(timeout, 0.05)
        r, _, _ = select.select(socks, [], [], timeout)
        for s in r:
            src = by_fd[s.fileno()]
            while True:
                try:
                    frame, addr = s.recvfrom(65535)
                except BlockingIOError:
                    break
                if addr[2] == socket.PACKET_OUTGOING:
                    continue
                t = time.time()
                kind, info = rtps.classify(frame)
                ip_len = (frame[16] << 8 | frame[17]) if frame[12:14] == b'\x08\x00' else len(frame) - 14
                vid = info.get('vid', '')
                stamp = info.get('stamp', '')
                sedp = info.get('sedp', '')
                log.write('U,%.6f,%d,%d,%s,%s,%s,%s,%s,%s\n' % (
                    t, src, ip_len, kind, vid, '' if stamp is None else stamp, info.get('prefix', ''),
                    sedp, info.get('endpoint_prefix', '')))
                if kind != 'other' or (len(frame) >= 42 and frame[12:14] == b'\x08\x00' and frame[23] == 17):
                    # The sender's veth hands over UDP with the checksum left to the hardware
                    # (offload): forwarded as it is, the receiver would drop it. IPv4 UDP may
                    # carry no checksum (0).
                    frame = bytearray(frame)
                    o = 14 + (frame[14] & 15) * 4 + 6
                    frame[o:o + 2] = b'\0\0'
                    frame = bytes(frame)
                mac_port[frame[6:12]] = src
                dst_mac = frame[0:6]
                if dst_mac[0] & 1 or dst_mac not in mac_port:
                    dsts = [d for d in range(n) if d != src]
                else:
                    d = mac_port[dst_mac]
                    dsts = [] if d == src else [d]
                start = t
                if rate > 0:
                    start = max(t, busy_until)
                    if (start - t) * rate + len(frame) > queue_limit:
                        log.write('Q,%.6f,%d,%d,%s\n' % (t, src, ip_len, kind))
                        continue
                    busy_until = start + len(frame) / rate
                    start = busy_until
                meta = '%d,%d,%s,%s,%s,%s,%s' % (src, ip_len, kind, vid, '' if stamp is None else stamp,
                                                  sedp, info.get('endpoint_prefix', ''))
                tx_loss = state[src]['tx_loss']
                for d in dsts:
                    st = state[d]
                    if rng.random() < tx_loss or rng.random() < st['loss']:
                        log.write('L,%.6f,%d,%d,%d,%s\n' % (t, d, src, ip_len, kind))
                        continue
                    due = start + st['delay'] + (rng.uniform(-st['jitter'], st['jitter']) if st['jitter'] else 0.0)
                    due = max(due, start)
                    seq += 1
                    heapq.heappush(pending, (due, seq, d, frame, meta))
    log.close()


if __name__ == '__main__':
    main()
