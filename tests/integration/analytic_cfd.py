#!/usr/bin/python3
"""analytic-logwall-py: an independent CFD service for the ArmorFlow coupling protocol, v1.

It shows that any program speaking proto/armorflow/v1/coupling.proto can stand in for ArmorFlow's
own CFD. Instead of solving the flow it imposes a prescribed analytic one:

  * a steady rough-bed log-law profile along x,  u(h) = (u*/kappa) ln(h / z0)  for h > z0, 0 below,
    with h = z - grid.origin[2] the height above the bed (the bottom face of the grid), z0 the
    roughness length (config key `roughness`), kappa = 0.41; u* is chosen so that the depth mean
    (1/H) * integral_0^H u dh over the grid height H equals the Advance's inlet velocity U:
        u(h) = U ln(h/z0) / M,   M = ln(H/z0) - 1 + z0/H,   u* = kappa U / M;
    v = w = 0; dynamic pressure p - rho g.x = 0 everywhere, so its gradient is 0;
  * forces on each particle (Schiller & Naumann 1933, per Clift, Grace & Weber 1978):
        w = u(h_p) e_x - v_p,  Re = rho d |w| / mu,
        Cd = 24/Re (1 + 0.15 Re^0.687) for Re <= 1000, 0.44 above,
        F_drag = 1/2 rho Cd (pi d^2 / 4) |w| w,
        F_buoyancy = -rho V g,  F_pressure_gradient = -V grad p_d = 0,
        F_total = F_drag + F_buoyancy, torque 0;
    the fluid velocity is the analytic profile at the particle centre (no grid interpolation,
    porosity is not used: a single sphere in an unhindered stream).

Only Debian packages: /usr/bin/python3, python3-zmq, python3-protobuf, python3-yaml, and protoc
(protobuf-compiler) to generate the message module at start-up from the .proto file.

Usage: analytic_cfd.py --listen ENDPOINT [--proto FILE] [--idle-timeout S] [--debug-delay S]
Exit codes (as ArmorFlow's): 0 after Shutdown, 2 refused configuration, 3 protocol violation,
5 coupler silent for --idle-timeout, 130 on SIGINT/SIGTERM, 8 internal error.
"""

import argparse
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from array import array

SOLVER_NAME = "analytic-logwall-py"
SOLVER_VERSION = "1.0.0"
PROTOCOL_VERSION = 1
KAPPA = 0.41  # von Karman constant
STATE_FORMAT = "analytic-logwall-py-state-1"

EXIT_CONFIG, EXIT_PEER, EXIT_TIMEOUT, EXIT_INTERNAL, EXIT_INTERRUPTED = 2, 3, 5, 8, 130

_stop = False


def log(msg):
    sys.stderr.write("%s: %s\n" % (SOLVER_NAME, msg))
    sys.stderr.flush()


class Fail(Exception):
    """An error to report to the coupler (Error message) before exiting with `code`."""

    def __init__(self, code, text):
        super().__init__(text)
        self.code = code
        self.text = text


def peer_error(text):
    return Fail(EXIT_PEER, "protocol violation: " + text)


# ---------------------------------------------------------------------------- protobuf module
def load_protocol(proto_file):
    """Generates coupling_pb2 with protoc into a temporary directory and imports it."""
    proto_file = os.path.abspath(proto_file)
    if not os.path.isfile(proto_file):
        raise Fail(EXIT_CONFIG, "protocol file %s not found (use --proto FILE)" % proto_file)
    # The import path of the .proto is armorflow/v1/coupling.proto below the 'proto' directory.
    root = os.path.dirname(os.path.dirname(os.path.dirname(proto_file)))
    rel = os.path.relpath(proto_file, root)
    protoc = shutil.which("protoc")
    if not protoc:
        raise Fail(EXIT_CONFIG, "protoc not found in PATH (apt-get install protobuf-compiler)")
    out = tempfile.mkdtemp(prefix="analytic-cfd-pb-")
    try:
        subprocess.run([protoc, "--proto_path=" + root, "--python_out=" + out, rel], check=True,
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        sys.path.insert(0, out)
        import importlib
        mod = importlib.import_module(rel[:-len(".proto")].replace("/", ".") + "_pb2")
    except subprocess.CalledProcessError as e:
        raise Fail(EXIT_CONFIG, "protoc failed on %s: %s" % (proto_file, e.stderr.decode(errors="replace")))
    finally:
        shutil.rmtree(out, ignore_errors=True)  # the module is loaded; the files can go
    return mod


# ---------------------------------------------------------------------------- raw arrays
_BIG = sys.byteorder == "big"
_DTYPE = {}  # filled after the protocol module is loaded: dtype enum -> (array typecode, bytes)


def to_array(typecode, data):
    a = array(typecode)
    a.frombytes(data)
    if _BIG and typecode != "B":
        a.byteswap()
    return a


def to_bytes(a):
    if _BIG and a.typecode != "B":
        a = array(a.typecode, a)
        a.byteswap()
    return a.tobytes()


class Incoming:
    """A received message: envelope + arrays checked against their descriptions."""

    def __init__(self, pb, frames):
        if not frames:
            raise peer_error("empty message")
        env = pb.Envelope()
        try:
            env.ParseFromString(frames[0])
        except Exception:
            raise peer_error("frame 0 (%d bytes) is not a protocol Envelope" % len(frames[0]))
        if not env.HasField("header"):
            raise peer_error("the envelope has no header")
        if env.header.protocol_version != PROTOCOL_VERSION:
            raise peer_error("protocol version mismatch: the coupler speaks version %d, %s speaks "
                             "version %d" % (env.header.protocol_version, SOLVER_NAME, PROTOCOL_VERSION))
        self.kind = env.WhichOneof("body")
        if self.kind is None:
            raise peer_error("the envelope carries no message")
        if env.header.sender != pb.ROLE_COUPLER:
            raise peer_error("%s from sender role %s, expected ROLE_COUPLER"
                             % (self.kind, pb.Role.Name(env.header.sender)))
        if not math.isfinite(env.header.time):
            raise peer_error("header time is not finite")
        self.env = env
        self.header = env.header
        self.body = getattr(env, self.kind)
        used = [False] * len(frames)
        used[0] = True
        self.arrays = {}
        for a in env.arrays:
            if a.frame == 0 or a.frame >= len(frames):
                raise peer_error("array '%s' refers to frame %d, the message has frames 1..%d"
                                 % (a.name, a.frame, len(frames) - 1))
            if used[a.frame]:
                raise peer_error("frame %d is used twice" % a.frame)
            used[a.frame] = True
            if a.dtype not in _DTYPE:
                raise peer_error("array '%s' has dtype %d" % (a.name, a.dtype))
            if len(a.shape) not in (1, 2):
                raise peer_error("array '%s' has %d dimensions, expected 1 or 2" % (a.name, len(a.shape)))
            code, size = _DTYPE[a.dtype]
            count = 1
            for s in a.shape:
                count *= s
            if len(frames[a.frame]) != count * size:
                raise peer_error("array '%s' frame has %d bytes, its shape %s needs %d"
                                 % (a.name, len(frames[a.frame]), list(a.shape), count * size))
            if a.name in self.arrays:
                raise peer_error("array '%s' appears twice" % a.name)
            self.arrays[a.name] = (a, to_array(code, frames[a.frame]))
        for f in range(1, len(frames)):
            if not used[f]:
                raise peer_error("frame %d is not described by any array" % f)

    def get(self, name, dtype, cols, rows=None):
        if name not in self.arrays:
            raise peer_error("%s: required array '%s' is missing" % (self.kind, name))
        ref, data = self.arrays[name]
        if ref.dtype != dtype:
            raise peer_error("array '%s' has dtype %d, expected %d" % (name, ref.dtype, dtype))
        want_dims = 1 if cols == 1 else 2
        if len(ref.shape) != want_dims or (want_dims == 2 and ref.shape[1] != cols):
            raise peer_error("array '%s' has shape %s, expected [n%s]"
                             % (name, list(ref.shape), "" if cols == 1 else ", %d" % cols))
        if rows is not None and ref.shape[0] != rows:
            raise peer_error("array '%s' has %d rows, expected %d" % (name, ref.shape[0], rows))
        if ref.dtype == self._f64:
            for i, v in enumerate(data):
                if not math.isfinite(v):
                    raise Fail(6, "non-finite value %r in '%s' row %d" % (v, name, i // cols))
        return data


class Outgoing:
    def __init__(self, pb):
        self.pb = pb
        self.env = pb.Envelope()
        self.frames = [b""]

    def add(self, name, data, cols, unit, location):
        a = self.env.arrays.add()
        a.name = name
        a.dtype = {"d": self.pb.DTYPE_FLOAT64, "Q": self.pb.DTYPE_UINT64, "B": self.pb.DTYPE_UINT8}[data.typecode]
        a.shape.append(len(data) // cols)
        if cols != 1:
            a.shape.append(cols)
        a.frame = len(self.frames)
        a.unit = unit
        a.location = location
        self.frames.append(to_bytes(data))


# ---------------------------------------------------------------------------- the physics
def schiller_naumann_cd(re):
    """Schiller & Naumann (1933) drag coefficient of a sphere; Newton regime 0.44 above Re 1000."""
    if re <= 1000.0:
        return 24.0 / re * (1.0 + 0.15 * re ** 0.687)
    return 0.44


class LogWallFlow:
    """The prescribed flow on the run's grid."""

    def __init__(self, grid, roughness):
        self.origin = list(grid.origin)
        self.spacing = list(grid.spacing)
        self.counts = list(grid.counts)
        self.z0 = roughness
        self.depth = self.counts[2] * self.spacing[2]
        if not (0 < self.z0 < self.depth):
            raise Fail(EXIT_CONFIG, "cfd.roughness = %g m: expected 0 < roughness < the grid height "
                       "%g m" % (self.z0, self.depth))
        H, z0 = self.depth, self.z0
        self.mean_factor = math.log(H / z0) - 1.0 + z0 / H  # (1/H) int_0^H max(ln(h/z0), 0) dh
        self.inlet = 0.0

    def cell_count(self):
        return self.counts[0] * self.counts[1] * self.counts[2]

    def shear_velocity(self):
        return KAPPA * self.inlet / self.mean_factor

    def u_at_height(self, h):
        if h <= self.z0:
            return 0.0
        return self.inlet * math.log(h / self.z0) / self.mean_factor

    def u_at(self, z):
        return self.u_at_height(z - self.origin[2])

    def layer_speeds(self):
        dz, z0 = self.spacing[2], self.origin[2]
        return [self.u_at(z0 + (k + 0.5) * dz) for k in range(self.counts[2])]

    def max_velocity(self):
        return max([abs(u) for u in self.layer_speeds()] + [0.0])

    def inside(self, p):
        return all(self.origin[d] <= p[d] <= self.origin[d] + self.counts[d] * self.spacing[d]
                   for d in range(3))


# ---------------------------------------------------------------------------- the service
class Service:
    def __init__(self, pb, sock, args):
        self.pb = pb
        self.sock = sock
        self.args = args
        self.state = "AwaitHello"
        self.seq_out = 0
        self.last_in = 0
        self.heartbeat_interval = 1.0
        self.flow = None
        self.porosity = None  # the DEM's latest porosity (only handed on in flow_porosity / output)
        self.time = 0.0
        self.step = 0
        self.req_step = 0
        self.req_time = 0.0
        self.busy_since = None
        self.last_beat = 0.0
        self.probes = []  # (name, [x, y, z])
        self.stable_step = 0.0
        self.setup = None

    # -- sending
    def send(self, fill, step=None, time_=None, out=None):
        out = out or Outgoing(self.pb)
        env = out.env
        self.seq_out += 1
        env.header.protocol_version = PROTOCOL_VERSION
        env.header.sender = self.pb.ROLE_CFD
        env.header.sequence = self.seq_out
        env.header.step = self.req_step if step is None else step
        env.header.time = self.req_time if time_ is None else time_
        fill(env)
        out.frames[0] = env.SerializeToString()
        self.sock.send_multipart(out.frames, copy=True)

    def send_error(self, code, text):
        def fill(env):
            env.error.code = code
            env.error.text = text
            env.error.origin = SOLVER_NAME
        self.send(fill)

    def tick(self):
        """Called between pieces of work: sends a Heartbeat every heartbeat_interval."""
        if _stop:
            raise Fail(EXIT_INTERRUPTED, "stopped by signal (SIGINT/SIGTERM) while computing")
        now = time.monotonic()
        if self.busy_since is not None and now - self.last_beat >= self.heartbeat_interval:
            busy = now - self.busy_since

            def fill(env):
                env.heartbeat.busy_seconds = busy
            self.send(fill)
            self.last_beat = now

    # -- state machine
    ALLOWED = {
        "AwaitHello": ("hello",),
        "AwaitSetup": ("setup", "hello"),
        "AwaitTimeStep": ("time_step", "restart_request"),
        "Running": ("advance", "output_request", "checkpoint_request", "restart_request", "time_step"),
    }

    def handle(self, frames):
        m = Incoming(self.pb, frames)
        if m.kind == "hello" and m.header.sequence == 1:
            self.last_in = 0  # a (new) coupler starts over
        if m.header.sequence != self.last_in + 1:
            raise peer_error("out-of-order message from the coupler: expected sequence %d, received "
                             "%d (%s)" % (self.last_in + 1, m.header.sequence, m.kind))
        self.last_in = m.header.sequence
        if m.kind == "heartbeat":
            return True
        if m.kind == "error":
            raise Fail(EXIT_PEER, "the coupler reported an error (code %d, from %s): %s"
                       % (m.body.code, m.body.origin, m.body.text))
        self.req_step, self.req_time = m.header.step, m.header.time
        if m.kind == "shutdown":
            log("shutdown: " + m.body.reason)
            self.send(lambda env: env.ack.SetInParent())
            return False
        if m.kind not in self.ALLOWED[self.state]:
            raise peer_error("%s is %s and expected %s, received %s"
                             % (SOLVER_NAME, self.state, " or ".join(self.ALLOWED[self.state]), m.kind))
        self.busy_since = self.last_beat = time.monotonic()
        try:
            getattr(self, "on_" + m.kind)(m)
        finally:
            self.busy_since = None
        return True

    def on_hello(self, m):
        if m.body.expected_role not in (self.pb.ROLE_CFD, self.pb.ROLE_UNSPECIFIED):
            log("the coupler expects role %s; this is a CFD solver" % self.pb.Role.Name(m.body.expected_role))
        log("hello from %s %s" % (m.body.coupler_name, m.body.coupler_version))

        def fill(env):
            r = env.hello_reply
            r.solver_name = SOLVER_NAME
            r.solver_version = SOLVER_VERSION
            r.role = self.pb.ROLE_CFD
            r.capabilities.extend(["two_way", "frozen_flow", "checkpoint", "output", "probes"])
        self.send(fill)
        self.state = "AwaitSetup"

    def on_setup(self, m):
        s = m.body
        g = s.grid
        if len(g.origin) != 3 or len(g.spacing) != 3 or len(g.counts) != 3:
            raise peer_error("RunSetup grid needs 3 values each for origin, spacing and counts")
        if not all(x > 0 and math.isfinite(x) for x in g.spacing) or not all(c >= 1 for c in g.counts):
            raise peer_error("RunSetup grid spacing must be positive and counts at least 1")
        if len(s.gravity) != 3:
            raise peer_error("RunSetup gravity needs 3 values, got %d" % len(s.gravity))
        if not (s.fluid_density > 0) or not (s.fluid_viscosity > 0):
            raise peer_error("RunSetup fluid density and viscosity must be positive")
        cfg = parse_config(s.solver_config_yaml)
        self.flow = LogWallFlow(g, cfg["roughness"])
        self.probes = cfg["probes"]
        for name, pos in self.probes:
            if not self.flow.inside(pos):
                raise Fail(EXIT_CONFIG, "cfd.probes: probe '%s' at %s is outside the grid" % (name, pos))
        self.rho, self.mu = s.fluid_density, s.fluid_viscosity
        self.gravity = list(s.gravity)
        self.time = s.start_time
        if s.heartbeat_interval > 0:
            self.heartbeat_interval = s.heartbeat_interval
        self.setup = s
        note_force_config(s.force_config_yaml)
        # No stability limit of its own: report one cell per step (CFL 1) at the fastest flow of
        # the schedule, so the field handed to the DEM is not coarser in time than on the grid.
        self.flow.inlet = s.max_inlet_velocity
        umax = self.flow.max_velocity()
        self.flow.inlet = 0.0
        self.stable_step = min(g.spacing) / umax if umax > 0 else (s.end_time - s.start_time or 1.0)
        log("%d cells, bed at z = %g m, depth %g m, z0 = %g m; stable step %g s at %g m/s; %d probes"
            % (self.flow.cell_count(), g.origin[2], self.flow.depth, self.flow.z0, self.stable_step,
               s.max_inlet_velocity, len(self.probes)))

        def fill(env):
            r = env.setup_reply
            r.stable_time_step = self.stable_step
            r.particle_count = 0
            r.cell_count = self.flow.cell_count()
            for name, pos in self.probes:
                r.probe_names.append(name)
                r.probe_positions.extend(pos)
        self.send(fill)
        self.state = "AwaitTimeStep"

    def on_time_step(self, m):
        if not (m.body.cfd_time_step > 0):
            raise peer_error("agreed CFD time step %g s is not positive" % m.body.cfd_time_step)
        self.interval = m.body.cfd_time_step
        self.send(lambda env: env.ack.SetInParent())
        self.state = "Running"

    # -- Advance
    def read_particles(self, m):
        pb = self.pb
        F64, U64 = pb.DTYPE_FLOAT64, pb.DTYPE_UINT64
        n_cells = self.flow.cell_count()
        por = m.get("porosity", F64, 1, n_cells)
        for c, e in enumerate(por):
            if e < 0.0 or e > 1.0 + 1e-12:
                raise peer_error("porosity of cell %d is %g, expected a value in [0, 1]" % (c, e))
        m.get("solid_velocity", F64, 3, n_cells)
        ids = m.get("particle_id", U64, 1)
        n = len(ids)
        if len(set(ids)) != n:
            raise peer_error("particle_id has repeated ids")
        p = {"id": ids, "porosity": por}
        for name, cols in (("particle_position", 3), ("particle_velocity", 3),
                           ("particle_angular_velocity", 3), ("particle_volume", 1),
                           ("particle_diameter", 1), ("particle_density", 1)):
            p[name] = m.get(name, F64, cols, n)
        for i in range(n):
            if not (p["particle_volume"][i] > 0 and p["particle_diameter"][i] > 0
                    and p["particle_density"][i] > 0):
                raise peer_error("particle id %d has a non-positive volume, diameter or density" % ids[i])
        return p

    def particle_force(self, pos, vel, d, vol):
        """(drag, buoyancy) in N on one sphere: Schiller-Naumann drag + -rho V g."""
        uf = self.flow.u_at(pos[2])
        w = (uf - vel[0], 0.0 - vel[1], 0.0 - vel[2])  # 0.0 - x: no -0.0
        wn = math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
        drag = (0.0, 0.0, 0.0)
        if wn > 0.0:
            re = self.rho * d * wn / self.mu
            k = 0.5 * self.rho * schiller_naumann_cd(re) * (math.pi * d * d / 4.0) * wn
            drag = (k * w[0], k * w[1], k * w[2])
        buoy = tuple(0.0 - self.rho * vol * g for g in self.gravity)
        return drag, buoy

    def forces(self, p, out):
        n = len(p["id"])
        tot, drg, zero, buo = array("d"), array("d"), array("d", [0.0]) * (3 * n), array("d")
        pos, vel = p["particle_position"], p["particle_velocity"]
        for i in range(n):
            self.tick()
            drag, buoy = self.particle_force(pos[3 * i:3 * i + 3], vel[3 * i:3 * i + 3],
                                             p["particle_diameter"][i], p["particle_volume"][i])
            drg.extend(drag)
            buo.extend(buoy)
            tot.extend(drag[d] + buoy[d] for d in range(3))
        out.add("force_id", array("Q", p["id"]), 1, "1", "particle")
        out.add("force_total", tot, 3, "N", "particle")
        out.add("force_drag", drg, 3, "N", "particle")
        out.add("force_pressure_gradient", zero, 3, "N", "particle")
        out.add("force_buoyancy", buo, 3, "N", "particle")
        out.add("force_extension", zero, 3, "N", "particle")
        out.add("force_torque", zero, 3, "N m", "particle")

    def cell_velocity(self):
        nx, ny, nz = self.flow.counts
        v = array("d")
        for u in self.flow.layer_speeds():
            row = array("d", (u, 0.0, 0.0)) * nx
            for _ in range(ny):
                self.tick()
                v.extend(row)
        return v

    def cell_porosity(self):
        return self.porosity if self.porosity is not None else array("d", [1.0]) * self.flow.cell_count()

    def probe_arrays(self, out):
        v = array("d")
        for _, pos in self.probes:
            v.extend((self.flow.u_at(pos[2]), 0.0, 0.0))
        out.add("probe_velocity", v, 3, "m/s", "probe")
        out.add("probe_pressure", array("d", [0.0]) * len(self.probes), 1, "Pa", "probe")

    def on_advance(self, m):
        pb, a = self.pb, m.body
        t0 = time.monotonic()
        target = a.target_time
        if not math.isfinite(target):
            raise peer_error("Advance target_time is not finite")
        if target < self.time - 1e-12 * max(1.0, abs(self.time)):
            raise peer_error("Advance to t = %.17g s is before this solver's time %.17g s" % (target, self.time))
        if not math.isfinite(a.inlet_velocity):
            raise peer_error("Advance inlet_velocity is not finite")
        particles = self.read_particles(m) if "porosity" in m.arrays else None
        if particles is not None:
            self.porosity = particles["porosity"]
        out = Outgoing(pb)
        stage = a.stage
        if stage == pb.STAGE_PRE_FLOW:
            self.flow.inlet = a.inlet_velocity  # steady: developed at once
        elif stage == pb.STAGE_ONE_WAY:
            self.flow.inlet = a.inlet_velocity  # the same as the pre-flow's: frozen
            if a.new_stage:
                n = self.flow.cell_count()
                out.add("flow_velocity", self.cell_velocity(), 3, "m/s", "cell")
                out.add("flow_pressure", array("d", [0.0]) * n, 1, "Pa", "cell")
                out.add("flow_pressure_gradient", array("d", [0.0]) * (3 * n), 3, "Pa/m", "cell")
                out.add("flow_porosity", array("d", self.cell_porosity()), 1, "1", "cell")
        elif stage == pb.STAGE_TWO_WAY:
            if particles is None:
                raise peer_error("two-way Advance without porosity and particle states")
            self.flow.inlet = a.inlet_velocity
            self.forces(particles, out)
        elif stage == pb.STAGE_SETTLE:
            # The flow is stopped ("CFD at rest"): the coupler sends inlet velocity 0.
            self.flow.inlet = a.inlet_velocity
        else:
            raise peer_error("Advance with stage %d" % stage)
        if self.args.debug_delay > 0:  # testing aid: pretend to be slow, keep heartbeats going
            end = time.monotonic() + self.args.debug_delay
            while time.monotonic() < end:
                time.sleep(0.01)
                self.tick()
        self.probe_arrays(out)
        self.time = target  # reached_time == target_time, exactly
        self.step = m.header.step
        umax = self.flow.max_velocity()
        elapsed = time.monotonic() - t0

        def fill(env):
            r = env.advance_reply
            r.stage = stage
            r.reached_time = target
            r.iterations = 0
            r.residual = 0.0
            r.max_velocity = umax
            r.warnings = 0
            r.stable_time_step = self.stable_step
            r.kinetic_energy = 0.0
            r.compute_seconds = elapsed
        self.send(fill, time_=target, out=out)

    # -- output, checkpoints
    def on_output_request(self, m):
        out = Outgoing(self.pb)
        n = self.flow.cell_count()
        out.add("out:velocity", self.cell_velocity(), 3, "m/s", "cell")
        out.add("out:pressure", array("d", [0.0]) * n, 1, "Pa (dynamic, p - rho g.x)", "cell")
        out.add("out:pressure_gradient", array("d", [0.0]) * (3 * n), 3, "Pa/m", "cell")
        out.add("out:porosity", array("d", self.cell_porosity()), 1, "1", "cell")

        def fill(env):
            env.output_reply.index = m.body.index
        self.send(fill, out=out)

    def on_checkpoint_request(self, m):
        state = json.dumps({"format": STATE_FORMAT, "time": self.time, "step": self.step,
                            "inlet_velocity": self.flow.inlet, "roughness": self.flow.z0},
                           sort_keys=True).encode()
        out = Outgoing(self.pb)
        out.add("state", array("B", state), 1, "1", "")

        def fill(env):
            env.checkpoint_reply.tag = m.body.tag
            env.checkpoint_reply.format = STATE_FORMAT
        self.send(fill, out=out)

    def on_restart_request(self, m):
        raw = m.get("state", self.pb.DTYPE_UINT8, 1).tobytes()
        try:
            st = json.loads(raw.decode())
        except ValueError:
            raise peer_error("RestartRequest '%s': state is not this solver's JSON" % m.body.tag)
        if not isinstance(st, dict) or st.get("format") != STATE_FORMAT:
            raise peer_error("RestartRequest '%s': state format %r, expected %s"
                             % (m.body.tag, st.get("format") if isinstance(st, dict) else None, STATE_FORMAT))
        if abs(st["roughness"] - self.flow.z0) > 1e-15:
            raise Fail(EXIT_CONFIG, "restart '%s' was written with roughness %g m, this run has %g m"
                       % (m.body.tag, st["roughness"], self.flow.z0))
        self.time, self.step, self.flow.inlet = float(st["time"]), int(st["step"]), float(st["inlet_velocity"])
        log("restarted from '%s' at t = %g s" % (m.body.tag, self.time))
        self.send(lambda env: env.ack.SetInParent())


def parse_config(text):
    """The cfd section: {roughness: m, probes: [{name, position: [x, y, z]}]}."""
    import yaml
    try:
        doc = yaml.safe_load(text) if text.strip() else {}
    except yaml.YAMLError as e:
        raise Fail(EXIT_CONFIG, "cfd section is not YAML: %s" % e)
    if doc is None:
        doc = {}
    if not isinstance(doc, dict):
        raise Fail(EXIT_CONFIG, "cfd section must be a mapping, got %s" % type(doc).__name__)
    known = {"roughness", "probes"}
    for k in doc:
        if k not in known:
            raise Fail(EXIT_CONFIG, "key 'cfd.%s' is not known to %s; expected one of: %s"
                       % (k, SOLVER_NAME, ", ".join(sorted(known))))
    z0 = doc.get("roughness", 0.01)
    if isinstance(z0, bool) or not isinstance(z0, (int, float)) or not (z0 > 0) or not math.isfinite(z0):
        raise Fail(EXIT_CONFIG, "key 'cfd.roughness' = %r: expected a positive number (m)" % (z0,))
    probes = []
    raw = doc.get("probes", []) or []
    if not isinstance(raw, list):
        raise Fail(EXIT_CONFIG, "key 'cfd.probes': expected a list of {name, position}")
    for i, p in enumerate(raw):
        if not isinstance(p, dict) or set(p) - {"name", "position"} or "position" not in p:
            raise Fail(EXIT_CONFIG, "key 'cfd.probes[%d]' = %r: expected {name, position: [x, y, z]}" % (i, p))
        pos = p["position"]
        if (not isinstance(pos, list) or len(pos) != 3
                or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in pos)):
            raise Fail(EXIT_CONFIG, "key 'cfd.probes[%d].position' = %r: expected 3 numbers (m)" % (i, pos))
        name = str(p.get("name", "probe%d" % i))
        if name in [q[0] for q in probes]:
            raise Fail(EXIT_CONFIG, "key 'cfd.probes[%d].name' = '%s': used twice" % (i, name))
        probes.append((name, [float(x) for x in pos]))
    return {"roughness": float(z0), "probes": probes}


def note_force_config(text):
    """The run's coupling.forces: this solver has a fixed force model; say so if they differ."""
    try:
        import yaml
        doc = yaml.safe_load(text) if text and text.strip() else {}
        law = ((doc or {}).get("drag") or {}).get("law")
    except Exception:
        law = None
    if law not in (None, "schiller_naumann"):
        log("note: coupling.forces.drag.law = %s; this solver always uses Schiller-Naumann drag + "
            "buoyancy (the DEM's one-way stage uses coupling.forces)" % law)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--listen", required=True, help="endpoint to bind: tcp://HOST:PORT or ipc://PATH")
    here = os.path.dirname(os.path.abspath(__file__))
    ap.add_argument("--proto", default=os.environ.get(
        "ARMORFLOW_PROTO", os.path.join(here, "..", "..", "proto", "armorflow", "v1", "coupling.proto")),
        help="coupling.proto to generate the message module from")
    ap.add_argument("--idle-timeout", type=float, default=30.0,
                    help="s: exit when the coupler sends nothing for this long after Hello")
    ap.add_argument("--debug-delay", type=float, default=0.0,
                    help="s: extra busy time per Advance (to exercise heartbeats)")
    args = ap.parse_args()

    def on_signal(*_):
        global _stop
        _stop = True
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)

    try:
        pb = load_protocol(args.proto)
    except Fail as e:
        log("error: " + e.text)
        return e.code
    _DTYPE.update({pb.DTYPE_FLOAT64: ("d", 8), pb.DTYPE_UINT64: ("Q", 8), pb.DTYPE_UINT8: ("B", 1)})
    Incoming._f64 = pb.DTYPE_FLOAT64
    assert array("d").itemsize == 8 and array("Q").itemsize == 8

    import zmq
    ctx = zmq.Context()
    sock = ctx.socket(zmq.DEALER)
    sock.setsockopt(zmq.LINGER, 2000)  # let the last reply (Ack, Error) leave before exiting
    try:
        sock.bind(args.listen)
    except zmq.ZMQError as e:
        log("error: cannot bind %s: %s" % (args.listen, e))
        return EXIT_PEER
    log("listening on " + args.listen)
    svc = Service(pb, sock, args)
    code = 0
    last_heard = time.monotonic()
    parent = os.getppid()
    poller = zmq.Poller()
    poller.register(sock, zmq.POLLIN)
    try:
        while True:
            if _stop:
                log("stopped by signal")
                code = EXIT_INTERRUPTED
                break
            if not poller.poll(200):
                if svc.state != "AwaitHello" and time.monotonic() - last_heard > args.idle_timeout:
                    log("error: no message from the coupler for %g s: it is gone; exiting" % args.idle_timeout)
                    code = EXIT_TIMEOUT
                    break
                if os.getppid() != parent:
                    log("error: the parent process is gone; exiting")
                    code = EXIT_TIMEOUT
                    break
                continue
            frames = sock.recv_multipart()
            last_heard = time.monotonic()
            try:
                if not svc.handle(frames):
                    break  # Shutdown acknowledged
            except Fail as e:
                log("error: " + e.text)
                try:
                    svc.send_error(e.code, e.text)
                except Exception:
                    pass
                code = e.code
                break
    except Exception as e:  # a bug in this program
        import traceback
        traceback.print_exc()
        try:
            svc.send_error(EXIT_INTERNAL, "internal error in %s: %r" % (SOLVER_NAME, e))
        except Exception:
            pass
        code = EXIT_INTERNAL
    sock.close()
    ctx.term()
    return code


if __name__ == "__main__":
    sys.exit(main())
