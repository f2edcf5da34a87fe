# Four-point (third-point) bending of a plain concrete beam in YADE (CPM law), with one optional
# "missing physics" effect built into the YADE model itself.  Written for concrete-dem's
# independent benchmark records: this file does not import the project's `dem` package.
#
#   OUT=dir SEED=17 EFFECT=flaw FLAW_X_MM=120 FLAW_DEPTH_MM=35 yade -n -x -j1 yade_beam.py
#
# Geometry and material follow the peer script (shared/peers/yade/fourpoint_cpm.py): a
# 535 x 105 x 105 mm beam, 450 mm span, loads at the span's thirds (150 mm load span), 5 mm
# spheres, CPM contact modulus 30 GPa, sigmaT 3.5 MPa, eps0 1e-4, relDuctility 30.  Loads and
# supports are the spheres of the top (bottom) layer in a 20 mm wide zone at each line: they move
# together vertically (a well-seated bearing), free horizontally and in rotation.
#
# EFFECT (environment variable) and its parameters:
#   none
#   roller_friction  MU          Coulomb friction (stick-slip) between each support-zone sphere and
#                                its bearing, along the beam axis: an elastic spring of stiffness
#                                K_T per sphere whose force is capped at MU x that sphere's support
#                                reaction (the anchor slides when it is exceeded). MU=inf: pinned.
#   flaw             FLAW_X_MM, FLAW_DEPTH_MM
#                                every cohesive bond crossing the plane x = FLAW_X_MM (from
#                                mid-span, + towards the right support) whose contact point lies
#                                below FLAW_DEPTH_MM (from the bottom face) is deleted after the
#                                bonds are made: a notch-like crack of that depth over the width.
#   surface_damage   SD_THICK_MM, SD_DAMAGE
#                                bonds whose contact point lies within SD_THICK_MM of the bottom
#                                face get E, G (hence kN, kT) and cohesion x (1 - SD_DAMAGE), eps0
#                                kept: tensile strength sigmaT = E eps0 reduced by the same factor.
#   softening        RELDUCT     CPM relDuctility of the whole beam (default 30).
#   strength_scatter SCATTER_COV, SCATTER_CORR_MM, SCATTER_SEED
#                                a log-normal random field (Gaussian-smoothed white noise on a 5 mm
#                                grid, correlation function exp(-r^2/l^2), l = SCATTER_CORR_MM) of
#                                mean 1 and coefficient of variation SCATTER_COV multiplies each
#                                bond's eps0 and eps_f (and cohesion) at its contact point: sigmaT
#                                scatters, E does not.
#   self_weight      GRAVITY (m/s^2), SETTLE_MS
#                                gravity on; the beam settles on its supports (load head not yet
#                                touching it, higher damping) for SETTLE_MS, then load and
#                                displacement are zeroed with the weight in place and the test runs.
# (compliance of the machine is not a property of the beam: generate.py adds it to the crosshead.)
#
# Output in OUT: curve.csv (time_s, head_m, deflection_m, load_N, reaction_N; every REC_EVERY
# steps), damage.csv (bonds with kappa > 2 eps0: contact point x,y,z (m, beam frame: x from the
# left end, z from the bottom), omega, kappa/eps0), packing.spheres, summary.json.
import os, time, json, math
import numpy as np
from yade import pack

t_start = time.time()
cpu_start = time.process_time()


def env(key, default):
    v = os.environ.get(key)
    return default if v is None else type(default)(v)


OUT = env('OUT', 'yade_out')
SEED = env('SEED', 1)
EFFECT = env('EFFECT', 'none')
LB, BB, DB = env('BEAM_L', 0.535), env('BEAM_B', 0.105), env('BEAM_D', 0.105)
SPAN = env('SPAN', 0.450)
LOAD_SPAN = SPAN / 3.0
R = env('RADIUS', 0.005)
YOUNG, POISSON = env('YOUNG', 30e9), env('POISSON', 0.2)
SIGMAT, EPS0 = env('SIGMAT', 3.5e6), env('EPS0', 1e-4)
RELDUCT = env('RELDUCT', 30.0)
RHO = env('DENSITY', 2500.0)
INTR = env('INTR', 1.5)
VEL = env('VEL', 0.05)            # head speed, m/s
RAMP = env('RAMP_S', 0.002)       # head accelerates smoothly over this time
DAMP = env('DAMPING', 0.2)
ZONE = env('ZONE_W', 0.02)
HEAD_MAX = env('HEAD_MAX_MM', 0.5) * 1e-3
STOP_FRAC = env('STOP_FRAC', 0.5)  # stop once the load fell below this fraction of the peak ...
REC_EVERY = env('REC_EVERY', 10)
SPHERES = env('SPHERES', '')
os.makedirs(OUT, exist_ok=True)
if EFFECT not in ('none', 'roller_friction', 'flaw', 'surface_damage', 'softening', 'strength_scatter',
                  'self_weight'):
    raise SystemExit('unknown EFFECT %r' % EFFECT)
if EFFECT != 'softening' and 'RELDUCT' in os.environ:
    raise SystemExit('RELDUCT is the softening effect: set EFFECT=softening')

mat = O.materials.append(CpmMat(young=YOUNG, poisson=POISSON, frictionAngle=math.atan(0.8), sigmaT=SIGMAT,
                                epsCrackOnset=EPS0, relDuctility=RELDUCT, density=RHO))

# ---- packing: its own for every SEED (no memoisation database: nothing is shared between runs)
if SPHERES:
    sp = SpherePack()
    sp.load(SPHERES)
else:
    sp = pack.randomDensePack(pack.inAlignedBox((0, 0, 0), (LB, BB, DB)), radius=R, rRelFuzz=0.0,
                              spheresInCell=env('SPHERES_IN_CELL', 2000), returnSpherePack=True, seed=SEED)
sp.save(os.path.join(OUT, 'packing.spheres'))
sp.toSimulation(material=mat)
t_pack = time.time() - t_start
bodies = list(O.bodies)
xc = LB / 2.0
x_sup = (xc - SPAN / 2, xc + SPAN / 2)
x_load = (xc - LOAD_SPAN / 2, xc + LOAD_SPAN / 2)


def zone_layer(x0, top):
    """ids of the spheres of the top (bottom) layer within ZONE/2 of the line x = x0"""
    near = [b for b in bodies if abs(b.state.pos[0] - x0) <= ZONE / 2]
    if top:
        face = max(b.state.pos[2] + b.shape.radius for b in near)
        return [b.id for b in near if b.state.pos[2] + 2 * b.shape.radius > face]
    face = min(b.state.pos[2] - b.shape.radius for b in near)
    return [b.id for b in near if b.state.pos[2] - 2 * b.shape.radius < face]


load_ids = zone_layer(x_load[0], True) + zone_layer(x_load[1], True)
sup_ids = zone_layer(x_sup[0], False) + zone_layer(x_sup[1], False)
gauge_ids = [b.id for b in bodies if abs(b.state.pos[0] - xc) < 2 * R and b.state.pos[2] < 1.5 * R]
for i in sup_ids:
    O.bodies[i].state.blockedDOFs = 'z'
    O.bodies[i].state.vel = Vector3(0, 0, 0)

GRAV = env('GRAVITY', 9.81) if EFFECT == 'self_weight' else 0.0
SETTLE = env('SETTLE_MS', 1.0) * 1e-3 if EFFECT == 'self_weight' else 0.0
phase = {'loading': SETTLE == 0.0, 't0': 0.0}


def start_loading():
    for i in load_ids:
        O.bodies[i].state.blockedDOFs = 'z'
        O.bodies[i].state.vel = Vector3(O.bodies[i].state.vel[0], O.bodies[i].state.vel[1], 0)
    phase['loading'] = True
    phase['t0'] = O.time
    newton.damping = DAMP


def drive():
    if not phase['loading']:
        if O.time >= SETTLE:
            start_loading()
            zero_gauges()
        return
    v = VEL * min(1.0, (O.time - phase['t0']) / RAMP)
    for i in load_ids:
        s = O.bodies[i].state
        s.vel = Vector3(s.vel[0], s.vel[1], -v)


# ---- roller friction: stick-slip springs between support spheres and their bearings (x only)
MU = env('MU', 0.0) if EFFECT == 'roller_friction' else 0.0
K_T = env('K_T', 5e7)  # N/m per sphere (below the bond stiffness ~2e8 N/m: time step unchanged)
anchor = {}
fric_log = {'max_total': 0.0, 'slipping': 0}


def friction():
    total = [0.0, 0.0]
    slip = 0
    for k, i in enumerate(sup_ids):
        b = O.bodies[i]
        x = b.state.pos[0]
        if i not in anchor:
            anchor[i] = x
        n = max(0.0, -O.forces.f(i)[2])  # the beam presses the support sphere down
        f = -K_T * (x - anchor[i])
        cap = MU * n
        if abs(f) > cap:
            f = math.copysign(cap, f)
            anchor[i] = x + f / K_T
            slip += 1
        O.forces.addF(i, Vector3(f, 0, 0))
        total[0 if x < xc else 1] += f
    fric_log['max_total'] = max(fric_log['max_total'], abs(total[0]), abs(total[1]))
    fric_log['slipping'] = slip


engines = [ForceResetter(),
           InsertionSortCollider([Bo1_Sphere_Aabb(aabbEnlargeFactor=INTR, label='bo1')]),
           InteractionLoop([Ig2_Sphere_Sphere_ScGeom(interactionDetectionFactor=INTR, label='ig2')],
                           [Ip2_CpmMat_CpmMat_CpmPhys()], [Law2_ScGeom_CpmPhys_Cpm()])]
if EFFECT == 'roller_friction':
    if math.isinf(MU):
        for i in sup_ids:
            O.bodies[i].state.blockedDOFs = 'xz'
    else:
        engines.append(PyRunner(iterPeriod=1, command='friction()'))
engines += [NewtonIntegrator(damping=DAMP if SETTLE == 0.0 else 0.6, gravity=(0, 0, -GRAV), label='newton'),
            CpmStateUpdater(iterPeriod=500),
            PyRunner(iterPeriod=5, command='drive()'),
            PyRunner(iterPeriod=REC_EVERY, command='record()')]
O.engines = engines
O.dt = 0.8 * PWaveTimeStep()
if SETTLE == 0.0:
    for i in load_ids:
        O.bodies[i].state.blockedDOFs = 'z'
        O.bodies[i].state.vel = Vector3(0, 0, 0)
O.step()  # makes the cohesive bonds (interaction radius INTR); later contacts are not cohesive
bo1.aabbEnlargeFactor = 1.0
ig2.interactionDetectionFactor = 1.0
bonds = [i for i in O.interactions if isinstance(i.phys, CpmPhys)]
n_bonds0 = len(bonds)
effect_info = {}

# ---- material effects, bond by bond (after the bonds exist, before the test moves anything)
if EFFECT == 'flaw':
    xf = xc + env('FLAW_X_MM', 0.0) * 1e-3
    af = env('FLAW_DEPTH_MM', 20.0) * 1e-3
    cut = []
    for i in bonds:
        x1, x2 = O.bodies[i.id1].state.pos[0], O.bodies[i.id2].state.pos[0]
        if (x1 - xf) * (x2 - xf) < 0 and i.geom.contactPoint[2] < af:
            cut.append((i.id1, i.id2))
    for a, b in cut:
        O.interactions.erase(a, b)
    effect_info = {'bonds_deleted': len(cut), 'x_mm_from_left': xf * 1e3}
elif EFFECT == 'surface_damage':
    th = env('SD_THICK_MM', 15.0) * 1e-3
    keep = 1.0 - env('SD_DAMAGE', 0.5)
    n = 0
    for i in bonds:
        if i.geom.contactPoint[2] < th:
            p = i.phys
            p.E *= keep
            p.G *= keep
            p.kn *= keep
            p.ks *= keep
            p.undamagedCohesion *= keep
            n += 1
    effect_info = {'bonds_damaged': n}
elif EFFECT == 'strength_scatter':
    cov = env('SCATTER_COV', 0.25)
    ell = env('SCATTER_CORR_MM', 50.0) * 1e-3
    rng = np.random.default_rng(env('SCATTER_SEED', 1))
    h = 0.005
    pad = int(math.ceil(2 * ell / h))
    shape = [int(math.ceil(s / h)) + 1 + 2 * pad for s in (LB, BB, DB)]
    g = rng.standard_normal(shape)
    # Gaussian smoothing of white noise with kernel std s gives correlation exp(-r^2/(4 s^2)): s = ell/2
    s = ell / 2 / h
    k = np.exp(-0.5 * (np.arange(-3 * int(s) - 1, 3 * int(s) + 2) / s) ** 2)
    k /= k.sum()
    for ax in range(3):
        g = np.apply_along_axis(lambda v: np.convolve(v, k, mode='same'), ax, g)
    g = g[pad:-pad, pad:-pad, pad:-pad]
    g = (g - g.mean()) / g.std()
    sl = math.sqrt(math.log(1 + cov * cov))
    fac = np.exp(sl * g - 0.5 * sl * sl)
    used = []
    for i in bonds:
        cp = i.geom.contactPoint
        ix = [min(max(int(round(cp[a] / h)), 0), fac.shape[a] - 1) for a in range(3)]
        f = float(fac[ix[0], ix[1], ix[2]])
        p = i.phys
        p.epsCrackOnset *= f
        p.epsFracture *= f
        p.undamagedCohesion *= f
        used.append(f)
    used = np.array(used)
    # the field's profile along the beam (section mean), for the truth file
    prof = fac.mean(axis=(1, 2))
    effect_info = {'bond_factor_mean': float(used.mean()), 'bond_factor_cov': float(used.std() / used.mean()),
                   'section_mean_factor_min_in_load_span': float(prof[int(x_load[0] / h):int(x_load[1] / h) + 1].min()),
                   'x_mm_weakest_section_in_span': float(
                       (int(x_sup[0] / h) + int(np.argmin(prof[int(x_sup[0] / h):int(x_sup[1] / h) + 1]))) * h * 1e3 - xc * 1e3)}

z_of = lambda ids: sum(O.bodies[i].state.pos[2] for i in ids) / len(ids)
gauge0 = {'mid': z_of(gauge_ids), 'head': z_of(load_ids), 'F': 0.0, 'R': 0.0}


def loads():
    F = sum(O.forces.f(i)[2] for i in load_ids)  # beam pushes the head spheres up
    Rr = -sum(O.forces.f(i)[2] for i in sup_ids)  # and the support spheres down
    return F, Rr


def zero_gauges():
    gauge0['mid'], gauge0['head'] = z_of(gauge_ids), z_of(load_ids)
    F, Rr = loads()
    gauge0['F'], gauge0['R'] = F, Rr
    gauge0['wR'] = Rr


rows = []
pk = {'F': 0.0, 'head': 0.0}


def record():
    if not phase['loading']:
        return
    F, Rr = loads()
    F -= gauge0['F']
    Rr -= gauge0['R']
    head = gauge0['head'] - z_of(load_ids)
    defl = gauge0['mid'] - z_of(gauge_ids)
    rows.append((O.time - phase['t0'], head, defl, F, Rr))
    if F > pk['F']:
        pk['F'], pk['head'] = F, head
    if O.iter % 1000 == 0:
        print('iter %d head %.4f mm load %.0f N' % (O.iter, head * 1e3, F), flush=True)
    if head > HEAD_MAX or (head > 2e-5 and head > 1.5 * pk['head'] and F < STOP_FRAC * pk['F']):
        O.pause()


if SETTLE == 0.0:
    zero_gauges()
t1 = time.time()
O.run()
O.wait()
t_run = time.time() - t1

with open(os.path.join(OUT, 'curve.csv'), 'w') as f:
    f.write('time_s,head_m,deflection_m,load_N,reaction_N\n')
    for r in rows:
        f.write('%.9g,%.9g,%.9g,%.9g,%.9g\n' % r)
n_dmg = 0
with open(os.path.join(OUT, 'damage.csv'), 'w') as f:
    f.write('x_m,y_m,z_m,omega,kappa_rel\n')
    for i in O.interactions:
        if isinstance(i.phys, CpmPhys) and i.phys.kappaD > 2 * i.phys.epsCrackOnset:
            cp = i.geom.contactPoint
            f.write('%.6g,%.6g,%.6g,%.4g,%.4g\n' % (cp[0], cp[1], cp[2], i.phys.omega,
                                                   i.phys.kappaD / i.phys.epsCrackOnset))
            n_dmg += 1
summary = dict(effect=EFFECT, seed=SEED, n_spheres=len(bodies), n_bonds=n_bonds0, n_load=len(load_ids),
               n_support=len(sup_ids), n_gauge=len(gauge_ids), steps=O.iter, dt=O.dt, pack_s=t_pack,
               run_s=t_run, wall_s=time.time() - t_start, cpu_s=time.process_time() - cpu_start,
               peak_load_N=pk['F'], head_at_peak_m=pk['head'], n_damaged_bonds=n_dmg, effect_info=effect_info,
               solid_fraction=sum(4 / 3 * math.pi * b.shape.radius ** 3 for b in bodies) / (LB * BB * DB),
               beam_m=[LB, BB, DB], span_m=SPAN, load_span_m=LOAD_SPAN, vel_m_per_s=VEL, damping=DAMP,
               mu=MU, k_t=K_T, friction_max_total_N=fric_log['max_total'], gravity=GRAV,
               weight_reaction_N=gauge0.get('wR', 0.0))
json.dump(summary, open(os.path.join(OUT, 'summary.json'), 'w'), indent=1)
print(json.dumps(summary))
