#!/usr/bin/env python3
"""pfsd's container image, built and run (ctest container.ImageRunsPfsd).

  image_test.py SOURCE_DIR IMAGE_BUILD_DIR HOST_PFS SERVICE_DOMAIN V2V_DOMAIN

Builds the runtime image from a tree already built on this host (`docker/image runtime
IMAGE_BUILD_DIR`, the Dockerfile's runtime stage with the tree's install in place of its build
stage), then runs it as compose.yaml does (read-only, no capabilities, no new privileges) on the
host network with the loopback transport, so nothing leaves the machine:

- pfsd starts through the entry point as the image's user (uid 10001, PID 1 of the container)
  and sends READY=1 to a notify socket the test mounts into the container;
- a second container of the image plays a scene (`pfsd-entrypoint sim`, i.e. `pfs sim`);
- the host's `pfs echo` (outside any container) receives maps on rt/pfs/map and the vehicle's
  samples on rt/pfs/v2v;
- SIGTERM (podman/docker kill) stops pfsd with exit status 0 within one second of its
  STOPPING=1 (and within 3 s of the kill command, whose own start-up takes ~0.5 s here).

Prints the image size, the time to READY and the container's memory. Exits 77 (ctest: skipped)
with the reason when it cannot run: not root, no container engine, no plain build tree.
"""
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import threading
import time

src, build_dir, host_pfs, domain, v2v_domain = sys.argv[1:6]
VEHICLE = 21
TAG = "localhost/pfsd:ctest"
image_script = os.path.join(src, "docker", "image")


def skip(why):
    print(f"SKIP: {why}")
    sys.exit(77)


def fail(why):
    print(f"FAIL: {why}")
    sys.exit(1)


if os.geteuid() != 0:
    skip("needs root (rootful podman, debootstrap for the base image)")
probe = subprocess.run([image_script, "engine"], capture_output=True, text=True)
if probe.returncode != 0:
    skip("no container engine (apt-get install podman runc, scripts/install-deps; or a Docker daemon)")
engine = probe.stdout.strip()
env = dict(os.environ)
if engine == "podman":
    env.setdefault("CONTAINERS_CONF", os.path.join(src, "docker", "containers.conf"))
if not os.path.exists(os.path.join(build_dir, "CMakeCache.txt")):
    skip(f"{build_dir} is not built (scripts/build build); the image is made from a plain build tree")
info = subprocess.run([engine, "info"], capture_output=True, text=True, env=env)
if info.returncode != 0:
    # The engine is installed but cannot run here: that is a broken machine, not a skip.
    fail(f"`{engine} info` failed:\n{info.stderr}")


def finished_at(text):
    """Seconds since the epoch of an engine's FinishedAt: podman's '2026-12-21 20:04:33.359599335
    +0000 UTC' or Docker's '2026-12-21T20:04:33.359599335Z' (both UTC)."""
    import calendar, re
    m = re.search(r"(\d+)-(\d+)-(\d+)[T ](\d+):(\d+):(\d+)(\.\d+)?", text)
    if not m:
        fail(f"cannot read FinishedAt '{text.strip()}'")
    whole = calendar.timegm(tuple(int(x) for x in m.groups()[:6]))
    return whole + float(m.group(7) or 0)


def run(*args, check=True, **kw):
    return subprocess.run(list(args), check=check, capture_output=True, text=True, env=env, **kw)


t0 = time.monotonic()
b = subprocess.run([image_script, "runtime", build_dir, TAG], capture_output=True, text=True, env=env)
if b.returncode != 0:
    print(b.stdout[-4000:], b.stderr[-4000:])
    fail("docker/image runtime failed")
print(b.stdout.strip().splitlines()[-1], f"(with the base image check: {time.monotonic() - t0:.1f} s)")
size = int(run(engine, "image", "inspect", "--format", "{{.Size}}", TAG).stdout.strip())
user = run(engine, "image", "inspect", "--format", "{{.Config.User}}", TAG).stdout.strip()
print(f"image {TAG}: {size / 1e6:.0f} MB, user {user}")
if user != "10001:10001":
    fail(f"the image runs as '{user}', not the user pfsd (10001:10001)")

work = tempfile.mkdtemp(prefix="pfsd-image-test.")
os.chmod(work, 0o755)
name = f"pfsd-ctest-{os.getpid()}"
sim_name = f"pfsd-ctest-sim-{os.getpid()}"
procs = []


def cleanup():
    for p in procs:
        if p.poll() is None:
            p.terminate()
            try:
                p.wait(5)
            except subprocess.TimeoutExpired:
                p.kill()
    for c in (name, sim_name):
        run(engine, "rm", "-f", "--ignore", c, check=False)
    shutil.rmtree(work, ignore_errors=True)


hardening = ["--network", "host", "--read-only", "--tmpfs", "/tmp", "--cap-drop", "ALL",
             "--security-opt", "no-new-privileges"]
try:
    # systemd's protocol, as the unit uses it: pfsd sends READY=1 once its DDS entities exist.
    notify_path = os.path.join(work, "notify.sock")
    notify = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    notify.bind(notify_path)
    os.chmod(notify_path, 0o777)  # pfsd runs as uid 10001
    notify.settimeout(0.1)

    # Read it all the time, as systemd does: sd_notify blocks on a full socket queue (ten
    # datagrams by default), which would stall pfsd's pipeline at its next STATUS= line.
    messages = []  # (monotonic time, wall time, message)

    def read_notify():
        while not notify_done.is_set():
            try:
                m = notify.recv(4096).decode()
                messages.append((time.monotonic(), time.time(), m))
            except socket.timeout:
                pass
            except OSError:
                return

    notify_done = threading.Event()
    reader = threading.Thread(target=read_notify, daemon=True)
    reader.start()

    def first(line):
        return next((t for t, _, m in list(messages) if line in m.split("\n")), None)

    def first_wall(line):
        return next((w for _, w, m in list(messages) if line in m.split("\n")), None)

    started = time.monotonic()
    run(engine, "run", "-d", "--name", name, *hardening,
        "-v", f"{work}:/run/pfsd-notify", "-e", "NOTIFY_SOCKET=/run/pfsd-notify/notify.sock",
        "-e", f"PFSD_VEHICLE_ID={VEHICLE}", "-e", f"PFSD_DOMAIN_ID={domain}",
        "-e", f"PFSD_V2V_DOMAIN_ID={v2v_domain}", "-e", "PFSD_TRANSPORT=loopback", TAG)
    ready_s = None
    while time.monotonic() - started < 30 and ready_s is None:
        t = first("READY=1")
        if t is not None:
            ready_s = t - started
            break
        state = run(engine, "inspect", "--format", "{{.State.Status}}", name).stdout.strip()
        if state != "running":
            print(run(engine, "logs", name, check=False).stdout)
            fail(f"the container is {state} before READY")
        time.sleep(0.05)
    if ready_s is None:
        print(run(engine, "logs", name, check=False).stdout)
        fail("no READY=1 within 30 s")
    print(f"READY=1 {ready_s:.2f} s after `{engine} run` (including the engine's own start-up)")

    # Who runs: PID 1 of the container is pfsd (the entry point exec'd it) as uid 10001.
    st = run(engine, "exec", name, "cat", "/proc/1/status").stdout
    uid = next(l.split()[1] for l in st.splitlines() if l.startswith("Uid:"))
    comm = next(l.split()[1] for l in st.splitlines() if l.startswith("Name:"))
    print(f"container PID 1: {comm}, uid {uid}")
    if comm != "pfsd" or uid != "10001":
        fail("PID 1 of the container is not pfsd as uid 10001")

    # Subscribers outside the container: the host's pfs.
    maps_out = open(os.path.join(work, "maps.jsonl"), "w")
    v2v_out = open(os.path.join(work, "v2v.jsonl"), "w")
    for topic, domain_id, out in (("rt/pfs/map", domain, maps_out), ("rt/pfs/v2v", v2v_domain, v2v_out)):
        procs.append(subprocess.Popen([host_pfs, "echo", topic, "--domain", domain_id, "--transport",
                                       "loopback"], stdout=out, stderr=subprocess.DEVNULL))
    time.sleep(1)

    # The scene from a second container of the image, through the entry point's `sim`.
    sim = run(engine, "run", "--rm", "--name", sim_name, *hardening, "-e", f"PFSD_DOMAIN_ID={domain}",
              "-e", "PFS_SIM_SCENE=inner_city", TAG, "sim", "--transport", "loopback",
              "--duration", "8", "--wait", "10", check=False, timeout=60)
    if sim.returncode != 0:
        print(sim.stdout, sim.stderr)
        fail("pfsd-entrypoint sim failed")

    mem = run(engine, "stats", "--no-stream", "--format", "{{.MemUsage}}", name, check=False)
    st = run(engine, "exec", name, "cat", "/proc/1/status").stdout
    rss = {l.split(":")[0]: l.split(":")[1].strip() for l in st.splitlines() if l.startswith(("VmRSS", "VmHWM"))}
    print(f"container memory after the scene: {mem.stdout.strip() or mem.stderr.strip()} (engine's stats); "
          f"pfsd VmRSS {rss.get('VmRSS')}, peak VmHWM {rss.get('VmHWM')}")
    time.sleep(0.5)
    for p in procs:
        p.send_signal(2)
        p.wait(5)
    maps_out.close()
    v2v_out.close()
    maps = [json.loads(l) for l in open(os.path.join(work, "maps.jsonl")) if l.strip()]
    v2v = [json.loads(l) for l in open(os.path.join(work, "v2v.jsonl")) if l.strip()]
    ours = [m for m in v2v if m.get("vehicle_id") == VEHICLE]
    print(f"host pfs echo: {len(maps)} maps on rt/pfs/map (domain {domain}), "
          f"{len(ours)} V2V samples of vehicle {VEHICLE} on rt/pfs/v2v (domain {v2v_domain})")
    # 8 s of scene at ~30 maps a second, V2V at its rate limit (10 a second by default).
    if len(maps) < 50:
        fail("fewer than 50 maps reached the host's subscriber")
    if len(ours) < 20:
        fail("fewer than 20 V2V samples reached the host's subscriber")

    # Stop: SIGTERM, as `docker stop` / `podman stop` send it. The stop time is the container's
    # FinishedAt (recorded by the engine when PID 1 exits) minus the wall time just before the
    # kill command started, so it includes the kill command's own start-up. (`podman wait` on a
    # running container does not return here when it exits: podman 4.3 with cgroupfs.)
    t_kill = time.time()
    run(engine, "kill", "--signal", "TERM", name)
    deadline = time.monotonic() + 10
    while True:
        state = run(engine, "inspect", "--format", "{{.State.Status}} {{.State.ExitCode}}", name).stdout.split()
        if state[0] == "exited" or time.monotonic() > deadline:
            break
        time.sleep(0.1)
    if state[0] != "exited":
        print(run(engine, "logs", name, check=False).stdout[-3000:])
        fail("pfsd still runs 10 s after SIGTERM")
    code = state[1]
    exited = finished_at(run(engine, "inspect", "--format", "{{.State.FinishedAt}}", name).stdout)
    total_s = exited - t_kill
    time.sleep(0.2)
    stopping_at = first_wall("STOPPING=1")
    notify_done.set()
    if stopping_at is None:
        fail("pfsd did not send STOPPING=1 on SIGTERM")
    # pfsd's own part: from STOPPING=1 (sent as it handles the signal) to the exit.
    stop_s = exited - stopping_at
    logs = run(engine, "logs", name, check=False)
    tail = (logs.stdout + logs.stderr).strip().splitlines()[-3:]
    print(f"SIGTERM -> STOPPING=1 -> exit status {code} {stop_s:.2f} s later; {total_s:.2f} s from "
          f"just before `{engine} kill` to the container's FinishedAt; last log lines:")
    for line in tail:
        print("   ", line)
    if code != "0":
        fail(f"pfsd exited with status {code} on SIGTERM")
    if stop_s > 1.0:
        fail(f"pfsd took {stop_s:.2f} s from STOPPING=1 to its exit (limit 1 s)")
    if total_s > 3.0:
        fail(f"{total_s:.2f} s from `{engine} kill` to the exit (limit 3 s with the engine's overhead)")
    print("PASS")
finally:
    cleanup()
