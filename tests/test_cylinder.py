"""Sphere-cylinder contact: naive reference, Coulomb limit, rolling without slip, reactions."""
import numpy as np
import pytest

from types import SimpleNamespace

from dem.kernels.roller import _cylinder_forces


def Cylinder(x, z, radius, kn, kt, mu, vx=0.0, vz=0.0, spin=0.0):
    """One rigid cylinder (axis along y), SI: the row of the solver's cylinder table, by name."""
    return SimpleNamespace(x=x, z=z, radius=radius, kn=kn, kt=kt, mu=mu, vx=vx, vz=vz, spin=spin)


def cylinder_forces(cyl, pos, vel, angvel, radii, cand, shear, force, torque, dt):
    """The kernel for one cylinder: adds its forces into ``force``/``torque``, returns (Fx, Fz, Ty, n)."""
    return _cylinder_forces(pos, vel, angvel, radii, cand, float(cyl.x), float(cyl.z), float(cyl.radius),
                            float(cyl.vx), float(cyl.vz), float(cyl.spin), float(cyl.kn), float(cyl.kt),
                            float(cyl.mu), float(dt), shear, force, torque)


def _reference(cyl, p, v, w, r, s, dt):
    """Slow, vector-form reference of the contact law for one sphere (returns F, T, new spring)."""
    c = np.array([cyl.x, 0.0, cyl.z])
    d_vec = p - c
    d_vec[1] = 0.0
    d = np.linalg.norm(d_vec)
    delta = cyl.radius + r - d
    if delta <= 0:
        return np.zeros(3), np.zeros(3), np.zeros(3)
    n = d_vec / d
    b_s = -(r - delta / 2) * n
    b_c = (cyl.radius - delta / 2) * n
    v_rel = (v + np.cross(w, b_s)) - (np.array([cyl.vx, 0, cyl.vz]) + np.cross([0, cyl.spin, 0], b_c))
    s_t = s - np.dot(s, n) * n  # rotate the spring into the current tangent plane, keeping its norm
    s = s_t / np.linalg.norm(s_t) * np.linalg.norm(s) if np.linalg.norm(s_t) > 0 else s_t
    s = s + cyl.kt * r * (v_rel - np.dot(v_rel, n) * n) * dt
    fn = cyl.kn * r * delta
    if np.linalg.norm(s) > cyl.mu * fn:
        s = s / np.linalg.norm(s) * cyl.mu * fn
    F = fn * n - s
    return F, np.cross(b_s, F), s


def test_kernel_matches_reference_on_random_states():
    rng = np.random.default_rng(3)
    cyl = Cylinder(x=0.01, z=-0.02, radius=0.02, kn=1e8, kt=2e7, mu=0.4, vx=0.01, vz=-0.02, spin=0.3)
    n = 200
    ang = rng.uniform(0, np.pi, n)
    dist = cyl.radius + 0.005 - rng.uniform(-1e-4, 2e-4, n)
    pos = np.c_[cyl.x + dist * np.cos(ang), rng.uniform(0, 0.1, n), cyl.z + dist * np.sin(ang)]
    vel = rng.normal(0, 0.05, (n, 3))
    angvel = rng.normal(0, 5, (n, 3))
    radii = np.full(n, 0.005)
    shear = np.zeros((n, 3))
    for k in range(n):  # springs partly out of the current tangent plane (the contact rotated)
        nrm = np.array([np.cos(ang[k]), 0, np.sin(ang[k])])
        t = rng.normal(0, 1, 3)
        shear[k] = (t - 0.9 * np.dot(t, nrm) * nrm) * rng.uniform(0, 3)
    force = np.zeros((n, 3))
    torque = np.zeros((n, 3))
    s0 = shear.copy()
    Fx, Fz, Ty, nact = cylinder_forces(cyl, pos, vel, angvel, radii, np.arange(n), shear, force, torque, 1e-6)
    sumF = np.zeros(3)
    for k in range(n):
        F, T, s = _reference(cyl, pos[k], vel[k], angvel[k], radii[k], s0[k], 1e-6)
        np.testing.assert_allclose(force[k], F, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(torque[k], T, rtol=1e-10, atol=1e-14)
        np.testing.assert_allclose(shear[k], s, rtol=1e-10, atol=1e-12)
        sumF += F
    assert nact == int(np.sum(dist < cyl.radius + 0.005))
    assert Fx == pytest.approx(-sumF[0]) and Fz == pytest.approx(-sumF[2])


def test_normal_force_and_no_tension():
    cyl = Cylinder(x=0, z=0, radius=0.02, kn=1e8, kt=1e7, mu=0.5)
    pos = np.array([[0.0, 0.0, 0.0249], [0.0, 0.0, 0.0251]])  # 0.1 mm overlap, and a 0.1 mm gap
    args = (np.zeros((2, 3)), np.zeros((2, 3)), np.full(2, 0.005), np.arange(2), np.zeros((2, 3)))
    force, torque = np.zeros((2, 3)), np.zeros((2, 3))
    Fx, Fz, Ty, nact = cylinder_forces(cyl, pos, *args, force, torque, 1e-6)
    assert nact == 1
    np.testing.assert_allclose(force[0], [0, 0, 1e8 * 0.005 * 1e-4], rtol=1e-9)
    np.testing.assert_array_equal(force[1], 0)
    assert Fz == pytest.approx(-1e8 * 0.005 * 1e-4)


def test_sliding_is_capped_by_coulomb_and_rolling_transmits_nothing():
    cyl = Cylinder(x=0, z=0, radius=0.02, kn=1e8, kt=1e8, mu=0.5)
    r = 0.005
    pos = np.array([[0.0, 0.0, 0.025 - 1e-4]])
    vel = np.array([[0.1, 0.0, 0.0]])
    shear, force, torque = np.zeros((1, 3)), np.zeros((1, 3)), np.zeros((1, 3))
    for _ in range(50):
        force[:] = 0
        torque[:] = 0
        cylinder_forces(cyl, pos, vel, np.zeros((1, 3)), np.full(1, r), np.arange(1), shear, force, torque, 1e-5)
    assert force[0, 0] == pytest.approx(-0.5 * 1e8 * r * 1e-4)  # full sliding friction, opposing the motion
    assert torque[0, 1] != 0
    # rolling without slip on a spinning roller: contact-point velocities equal -> no tangential force
    arm_s, arm_c = r - 0.5e-4, 0.02 - 0.5e-4
    spin_c = 0.1 / arm_c  # roller surface at the top moves with +x speed 0.1... (e_y x (0,0,arm_c)) = +arm_c x
    cyl2 = Cylinder(x=0, z=0, radius=0.02, kn=1e8, kt=1e8, mu=0.5, spin=spin_c)
    w_s = np.array([[0.0, 0.0, 0.0]])
    shear[:] = 0
    force[:] = 0
    torque[:] = 0
    cylinder_forces(cyl2, pos, vel, w_s, np.full(1, r), np.arange(1), shear, force, torque, 1e-5)
    assert abs(force[0, 0]) < 1e-9 * 1e4


def _block(seed=5):
    """A small bonded block of 10 mm spheres resting on a support roller, a nose above it."""
    rng = np.random.default_rng(seed)
    g = np.stack(np.meshgrid(np.arange(6), np.arange(2), np.arange(3), indexing="ij"), -1).reshape(-1, 3)
    pos = (g * 0.0098 + rng.uniform(-2e-4, 2e-4, g.shape)).astype(float)
    rad = np.full(len(pos), 0.005)
    return pos, rad


def _python_loop_reference(pos, rad, tab, kinds, inertia, cands, tr, vr, n_steps):
    """The pre-compiled way (flexure before): Python calls _all_cylinders, updates the cylinders
    and runs one solver step at a time, with the forces passed as external forces."""
    from dem.kernels.roller import _all_cylinders
    from dem.model.simulation import Simulation
    sim = Simulation(pos, rad, threads=1)
    cyl = tab.copy()
    ptr = np.concatenate([[0], np.cumsum([len(c) for c in cands])]).astype(np.int64)
    idx = sim.internal_index(np.concatenate(cands))
    shear = np.zeros((idx.size, 3))
    out = np.zeros((len(cyl), 4))
    travel = 0.0
    hist = []
    for _ in range(n_steps):
        v = float(np.interp(sim.time, tr, vr))
        _all_cylinders(sim.pos, sim.vel, sim.angvel, sim.rad, ptr, idx, cyl, shear, sim.ext_force, sim.ext_torque,
                       sim.dt, out)
        for c in range(len(cyl)):
            cyl[c, 5] = 0.0 if kinds[c] & 1 else cyl[c, 5] + sim.dt * out[c, 2] / inertia[c]
            if kinds[c] & 2:
                cyl[c, 4] = -v
                cyl[c, 1] -= v * sim.dt
        travel += v * sim.dt
        sim.run(1)
        hist.append(out.copy())
    return sim, cyl, np.array(hist), travel


def test_compiled_cylinders_equal_the_python_stepping_loop_bit_for_bit():
    from dem.kernels.roller import CYL_FIXED_FREE, CYL_FIXED_LOCKED, CYL_PRESCRIBED
    from dem.model.simulation import Simulation
    pos, rad = _block()
    R = 0.01
    def axis_z(x, top, gap):  # axis height where the cylinder at x is ``gap`` off the nearest sphere
        dx = np.abs(pos[:, 0] - x)
        near = dx < R + 0.005
        h = np.sqrt((R + 0.005 + gap) ** 2 - dx[near] ** 2)
        return (pos[near, 2] + h).max() if top else (pos[near, 2] - h).min()

    # supports under the end columns, pressed 20 um in; a nose 10 um above the fourth column
    tab = np.array([[0.0, axis_z(0.0, False, -2e-5), R, 0, 0, 0, 1e9, 2e8, 0.5],
                    [0.049, axis_z(0.049, False, -2e-5), R, 0, 0, 0, 1e9, 2e8, 0.5],
                    [0.0294, axis_z(0.0294, True, 1e-5), R, 0, 0, 0, 1e9, 2e8, 0.5]])
    kinds = [CYL_FIXED_LOCKED, CYL_FIXED_FREE, CYL_PRESCRIBED]
    inertia = np.full(3, 1e-6)
    cands = [np.arange(len(pos))] * 3
    tr, vr = np.array([0.0, 2e-5, 1.0]), np.array([0.0, 0.5, 0.5])
    n = 300
    ref, cyl_ref, hist_ref, travel_ref = _python_loop_reference(pos, rad, tab, kinds, inertia, cands, tr, vr, n)
    sim = Simulation(pos, rad, threads=1)
    sim.set_cylinders(tab, kinds, inertia, cands, tr, vr)
    hist = []
    sim.run(n, callback=lambda s: hist.append(s.cyl_reaction.copy()), every=1)
    hist = np.array(hist)
    assert np.abs(hist_ref[:, :, 1]).max() > 0 and hist_ref[-1, 2, 3] > 0  # the nose touches and pushes
    np.testing.assert_array_equal(hist, hist_ref)
    np.testing.assert_array_equal(sim.cyl, cyl_ref)
    np.testing.assert_array_equal(sim.positions, ref.positions)
    np.testing.assert_array_equal(sim.angular_velocities, ref.angular_velocities)
    assert sim.cyl_travel[2] == travel_ref and sim.cyl_travel[0] == 0.0
    assert sim.cyl[0, 5] == 0.0 and sim.cyl[1, 5] != 0.0  # locked vs free spin
    # the same run in chunks of 7 steps gives the same state (state lives in the solver)
    sim2 = Simulation(pos, rad, threads=1)
    sim2.set_cylinders(tab, kinds, inertia, cands, tr, vr)
    done = 0
    while done < n:
        done += sim2.run(min(7, n - done))
    np.testing.assert_array_equal(sim2.positions, sim.positions)
    np.testing.assert_array_equal(sim2.cyl_reaction, sim.cyl_reaction)


def test_set_cylinders_rejects_bad_tables():
    from dem.model.simulation import Simulation, SolverError
    pos, rad = _block()
    sim = Simulation(pos, rad, threads=1)
    row = [0.0, -0.02, 0.01, 0, 0, 0, 1e9, 2e8, 0.5]
    with pytest.raises(SolverError, match="columns"):
        sim.set_cylinders([row[:8]], [0], [1e-6], [[0]])
    with pytest.raises(SolverError, match="radius"):
        sim.set_cylinders([row[:2] + [0.0] + row[3:]], [0], [1e-6], [[0]])
    with pytest.raises(SolverError, match="inertia"):
        sim.set_cylinders([row], [0], [0.0], [[0]])
    with pytest.raises(SolverError, match="kind"):
        sim.set_cylinders([row], [7], [1e-6], [[0]])
    with pytest.raises(SolverError, match="out of range"):
        sim.set_cylinders([row], [1], [0.0], [[len(pos)]])
