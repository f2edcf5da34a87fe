"""The DEM solver (dem.model.simulation, dem.model.boundary) against analytic values and conservation laws."""
import math

import numpy as np
import pytest

from dem.model.boundary import BoundaryError, PrescribedGroup
from dem.model.cpm import CpmParams
from dem.model.simulation import Simulation, SolverError, TimeStepError, pwave_time_step

P = CpmParams()
R = 0.005


def omega_analytic(kappa, p=P):
    """ω(κ): seed paper eq. 3 (YADE's exponential), or for ``softening="mc2010"`` the ω that puts
    σ = (1 − ω) E κ on fib MC2010's bilinear σ(w) = ft (1 − 0.8 w/w1), ft (0.25 − 0.05 w/w1), 0,
    with ft = E ε0, w = κ − ε0 and w1 = εf."""
    if kappa <= p.eps0:
        return 0.0
    ef = p.rel_ductility * p.eps0
    if p.softening == "mc2010":
        w, ft = kappa - p.eps0, p.young * p.eps0
        sig = ft * (1 - 0.8 * w / ef) if w <= ef else (ft * (0.25 - 0.05 * w / ef) if w <= 5 * ef else 0.0)
        return 1.0 - sig / (p.young * kappa)
    return 1.0 - p.eps0 / kappa * math.exp(-(kappa - p.eps0) / ef)


def lattice(nx, ny, nz, spacing=2.05 * R, jitter=0.1 * R, seed=1):
    rng = np.random.default_rng(seed)
    g = np.stack(np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij"), -1).reshape(-1, 3)
    pos = g * spacing + rng.uniform(-jitter, jitter, g.shape)
    return pos, np.full(len(pos), R)


def test_time_step_is_pwave_and_too_large_step_refused():
    pos = np.array([[0, 0, 0], [2.1 * R, 0, 0]])
    sim = Simulation(pos, R, P)
    crit = R / math.sqrt(P.young / P.density)
    assert sim.dt_critical == pytest.approx(crit, rel=1e-15)
    assert sim.dt == pytest.approx(0.8 * crit, rel=1e-15)
    assert pwave_time_step([R, 2 * R], P.young, P.density) == pytest.approx(crit)
    with pytest.raises(TimeStepError, match="stability limit"):
        Simulation(pos, R, P, dt=1.01 * crit)
    with pytest.raises(TimeStepError, match="dt_safety"):
        Simulation(pos, R, P, dt_safety=1.2)
    with pytest.raises(TimeStepError, match="stability limit"):
        sim.set_dt(2 * crit)


def test_bad_input_names_the_sphere():
    with pytest.raises(SolverError, match="sphere 1"):
        Simulation([[0, 0, 0], [1, 0, 0]], [R, -R], P)
    with pytest.raises(SolverError, match="positions"):
        Simulation([[0, 0], [1, 0]], R, P)
    with pytest.raises(BoundaryError, match="DOF"):
        PrescribedGroup([0], dofs="q")


def test_bonds_form_below_interaction_radius_only():
    pos = np.array([[0, 0, 0], [2.9 * R, 0, 0], [2.9 * R + 3.1 * R, 0, 0]])
    sim = Simulation(pos, R, P)
    assert sim.n_bonds == 1
    assert sorted(sim.bond_pairs[0]) == [0, 1]
    bs = sim.bond_state()
    assert bs["L0"][0] == pytest.approx(2.9 * R)
    assert bs["area"][0] == pytest.approx(math.pi * R * R)


@pytest.mark.parametrize("law", ["exponential", "mc2010"])
def test_two_sphere_tension_unload_reload_to_failure(law):
    """A bond pulled apart, pushed back into compression and pulled to failure (eq. 2-3; with the
    MC2010 law, on its bilinear curve)."""
    P = CpmParams(softening=law)
    L0 = 2.02 * R
    sim = Simulation([[0, 0, 0], [L0, 0, 0]], R, P, damping=0.2)
    v = 0.02
    t1, t2 = 900 * sim.dt, 2000 * sim.dt
    eps = 1e-12
    sim.add_group(PrescribedGroup([0], (1, 0, 0), [0.0], [0.0], dofs="xyz"))
    sim.add_group(PrescribedGroup([1], (1, 0, 0), [0, t1, t1 + eps, t2, t2 + eps], [v, v, -v, -v, v],
                                  dofs="xyz", update_every=1))
    A = math.pi * R * R
    rows = []
    prev = {"d": L0}

    def cb(s):
        bs = s.bond_state()
        rows.append((prev["d"], bs["sigma_n"][0], bs["omega"][0], s.forces[0, 0]))
        x = s.positions
        prev["d"] = float(np.linalg.norm(x[1] - x[0]))
    sim.run(6000, callback=cb, every=1)
    kappa = 0.0
    saw_unload = saw_compression = False
    smax = 0.0
    for d, sn, w, f0 in rows:
        e = (d - L0) / L0
        kappa = max(kappa, e)
        we = omega_analytic(kappa, P)
        se = (1 - (we if e > 0 else 0.0)) * P.young * e
        assert sn == pytest.approx(se, rel=1e-9, abs=1e-3)
        assert w == pytest.approx(we, rel=1e-10, abs=1e-14)
        assert f0 == pytest.approx(sn * A, rel=1e-12, abs=1e-9)
        if e < kappa - 1e-6 and e > 0:
            saw_unload = True
            assert sn / e == pytest.approx((1 - omega_analytic(kappa, P)) * P.young, rel=1e-7)
        if e < 0:
            saw_compression = True
        smax = max(smax, sn)
    assert saw_unload and saw_compression
    assert kappa > 50 * P.eps0  # pulled far into softening
    assert rows[-1][2] > 0.8


def _free_cluster(damping, seed=3, dt_safety=0.1):
    pos, rad = lattice(3, 3, 2, seed=seed)
    sim = Simulation(pos, rad, P, damping=damping, dt_safety=dt_safety)
    rng = np.random.default_rng(seed)
    sim.set_velocities(rng.normal(0, 2e-3, (len(pos), 3)))
    sim.set_angular_velocities(rng.normal(0, 0.3, (len(pos), 3)))
    return sim


def _energy_series(sim, steps, every):
    energy = []

    def cb(s):
        e = s.energies()
        energy.append(e["kinetic"] + e["elastic"])
        assert s.bond_state()["kappa"].max() < P.eps0  # stays elastic
    sim.run(steps, callback=cb, every=every)
    return np.array(energy)


def test_undamped_axial_vibration_conserves_energy():
    """Undamped axial vibration of a 5-sphere chain: kinetic (velocities synchronised with the
    positions) + elastic energy constant within 0.5 % over ~25 periods (leap-frog scatter
    ~ (ω dt)², ω dt <= 0.07 here) and without drift."""
    pos = np.array([[k * 2.03 * R, 0, 0] for k in range(5)])
    sim = Simulation(pos, R, P, damping=0.0, dt_safety=0.05)
    sim.set_velocities([[1e-3 * (-1) ** k, 0, 0] for k in range(5)])
    energy = _energy_series(sim, 20000, 20)
    e0 = energy[0]
    assert e0 > 0
    assert np.max(np.abs(energy - e0)) / e0 < 5e-3


def test_undamped_3d_vibration_energy_bounded():
    """Bonded 3-D cluster with shear and rotation: YADE's shear kinematics (relative velocity
    scaled by α = (r1+r2)/d, radius branch vectors, first-order rotation of εT) is not exactly
    work-conjugate to the torques at the contact point, so the energy is conserved only
    approximately: within 10 % over 20,000 steps and without systematic growth."""
    sim = _free_cluster(0.0, dt_safety=0.05)
    energy = _energy_series(sim, 20000, 20)
    e0 = energy[0]
    assert np.max(np.abs(energy - e0)) / e0 < 0.1
    assert abs(energy[-100:].mean() - e0) / e0 < 0.05


def test_two_sphere_period_matches_spring_mass():
    L0 = 2.02 * R
    sim = Simulation([[0, 0, 0], [L0, 0, 0]], R, P, damping=0.0, dt_safety=0.05)
    sim.set_velocities([[-1e-3, 0, 0], [1e-3, 0, 0]])
    x = []
    sim.run(8000, callback=lambda s: x.append(s.pos[:, 0].ptp() if hasattr(s.pos, "ptp") else np.ptp(s.pos[:, 0])),
            every=1)
    x = np.array(x) - L0
    up = np.nonzero((x[:-1] < 0) & (x[1:] >= 0))[0]
    period = np.mean(np.diff(up)) * sim.dt
    m = 4 / 3 * math.pi * R ** 3 * P.density
    k = P.young * math.pi * R * R / L0
    expected = 2 * math.pi * math.sqrt((m / 2) / k)
    assert len(up) >= 3
    assert period == pytest.approx(expected, rel=0.01)


def test_damped_vibration_decays():
    sim = _free_cluster(0.2)
    e0 = sim.energies()["kinetic"]
    sim.run(20000)
    e = sim.energies()
    assert e["kinetic"] + e["elastic"] < 0.05 * e0
    assert e["damping"] > 0.5 * e0


def test_forces_and_moments_balance():
    """Newton's third law with torques at the contact point: Σ F = 0 and Σ (x × F + T) = 0."""
    sim = _free_cluster(0.0, dt_safety=0.8)
    sim.run(299)
    x = sim.positions  # the forces of the next step act on these positions
    sim.run(1)
    F = sim.forces
    T = sim.torques
    scale = np.abs(F).max()
    assert scale > 0
    assert np.allclose(F.sum(axis=0), 0, atol=1e-12 * scale * len(F))
    M = np.cross(x, F).sum(axis=0) + T.sum(axis=0)
    assert np.allclose(M, 0, atol=1e-10 * scale * R * len(F))
    assert np.abs(T).max() > 0  # shear forces do create torques


def test_non_cohesive_contact_compression_only_from_first_touch():
    """Two unbonded spheres collide: the contact appears when d < r1 + r2 with L0 = that d,
    repels with E A (L0 - d)/L0 and carries no tension (it switches off when d > L0)."""
    gap = 3.02 * R  # beyond 1.5 (r1 + r2): no bond
    sim = Simulation([[0, 0, 0], [gap, 0, 0]], R, P, skin=0.02 * R)
    assert sim.n_bonds == 0
    v = 2.0
    t_back = 2500 * sim.dt
    sim.add_group(PrescribedGroup([0], (1, 0, 0), [0.0], [0.0], dofs="xyz"))
    sim.add_group(PrescribedGroup([1], (1, 0, 0), [0, t_back, t_back + 1e-12], [-v, -v, v], dofs="xyz"))
    A = math.pi * R * R
    prev = {"d": gap}
    rows = []

    def cb(s):
        rows.append((prev["d"], s.forces[1, 0]))
        prev["d"] = float(np.linalg.norm(s.positions[1] - s.positions[0]))
    sim.run(3100, callback=cb, every=1)
    L0 = None
    n_contact = 0
    for d, f1 in rows:
        if L0 is None and d < 2 * R:
            L0 = d
        if L0 is not None and d < L0:
            n_contact += 1
            assert f1 == pytest.approx(P.young * A * (L0 - d) / L0, rel=1e-9)
        elif L0 is not None and d >= L0:
            assert f1 == 0.0
        else:
            assert f1 == 0.0
    assert L0 is not None and n_contact > 100
    assert sim.n_verlet_builds > 3


def _pulled_block(threads):
    pos, rad = lattice(6, 3, 3, seed=5)
    sim = Simulation(pos, rad, P, threads=threads)
    top = np.nonzero(pos[:, 0] > pos[:, 0].max() - R)[0]
    bot = np.nonzero(pos[:, 0] < pos[:, 0].min() + R)[0]
    sim.add_group(PrescribedGroup(bot, (1, 0, 0), [0.0], [0.0], dofs="x"))
    sim.add_group(PrescribedGroup(top, (1, 0.3, 0), [0, 2e-4], [0, 0.2], dofs="xy", update_every=10))
    sim.run(1500)
    return sim


def test_deterministic_and_thread_count_independent():
    a = _pulled_block(1)
    b = _pulled_block(1)
    c = _pulled_block(2)
    assert a.bond_state()["kappa"].max() > 5 * P.eps0  # the block has cracked
    for other in (b, c):
        assert np.array_equal(a.positions, other.positions)
        assert np.array_equal(a.velocities, other.velocities)
        assert np.array_equal(a.angular_velocities, other.angular_velocities)
        for k in ("omega", "kappa", "sigma_n", "sigma_t"):
            assert np.array_equal(a.bond_state()[k], other.bond_state()[k])


def test_prescribed_group_moves_together_and_ramps():
    pos, rad = lattice(4, 3, 3, seed=2)
    sim = Simulation(pos, rad, P)
    top = np.nonzero(pos[:, 2] > pos[:, 2].max() - R)[0]
    g = PrescribedGroup(top, (0, 0, -1), [0, 100 * sim.dt], [0, 0.05], dofs="z", update_every=10)
    sim.add_group(g)
    z0 = sim.positions[top, 2].copy()
    sim.run(55)
    # velocity set at step 50 (updates at steps 10, 20, ..., t = step dt): v = 0.05 * 50/100
    assert np.allclose(sim.velocities[top, 2], -0.025, rtol=1e-12)
    dz = sim.positions[top, 2] - z0
    assert np.allclose(dz, dz[0], rtol=1e-12)
    # expected head displacement: sum over steps of dt * v(step), v piecewise constant in tens
    exp = 0.0
    vcur = 0.0
    for step in range(55):
        exp += sim.dt * vcur
        if step > 0 and step % 10 == 0:
            vcur = 0.05 * min(1.0, step * sim.dt / (100 * sim.dt))
    assert -dz[0] == pytest.approx(exp, rel=1e-12)


def _random_bond_state(sim, rng):
    """Strains up to a few ε0 in a small lattice: damaged, slipping, compressed bonds."""
    b = sim.bonds
    nb = len(b)
    sim.vel[:] = rng.normal(0, 0.05, sim.vel.shape)
    sim.angvel[:] = rng.normal(0, 20.0, sim.angvel.shape)
    sim.pos[:] += rng.normal(0, 3e-3 * R, sim.pos.shape)
    b.set("eps_t", rng.normal(0, 2 * P.eps0, (nb, 3)))
    kappa = rng.uniform(0, 3 * P.eps0, nb)
    b.set("kappa", kappa)
    b.set("omega", [1.0 - P.eps0 / k * math.exp(-(k - P.eps0) / (P.rel_ductility * P.eps0)) if k > P.eps0 else 0.0
                    for k in kappa])
    b.set("f_eps0", rng.uniform(0.5, 1.5, nb))  # per-bond strength factors are honoured by both kernels
    b.set("f_c0", rng.uniform(0.5, 1.5, nb))


@pytest.mark.parametrize("eps_soft,law", [(None, 0), (-2e-5, 0), (None, 1)])
def test_block_bond_kernel_equals_the_scalar_contact_pass_bit_for_bit(eps_soft, law):
    """The SIMD block kernel of the bonds and the scalar contact pass give the same bits in every
    array they write, on a random state with damaged, slipping and compressed bonds (and, with
    eps_soft < 0, softening ones), over several calls, with a last block that is not full."""
    from dem.kernels.bond_blocks import BLOCK, _bond_pass
    from dem.kernels.integrate import _contact_pass
    from dem.model.simulation import _ContactSet

    pos, rad = lattice(12, 9, 8, jitter=0.15 * R, seed=7)
    sim = Simulation(pos, rad, P, threads=1)
    b = sim.bonds
    nb = len(b)
    assert nb > 2 * BLOCK and nb % BLOCK != 0
    _random_bond_state(sim, np.random.default_rng(11))
    names = ("L0", "refpd", "area", "nrm", "eps_t", "eps_tpl", "eps_npl", "eps_n", "sig_n", "kappa", "omega",
             "w_n", "w_pl", "f_eps0", "f_c0")
    ref = _ContactSet(b.i, b.j, sim.pos, sim.rad, True, sim.n)
    for k in names:
        getattr(ref, k)[...] = getattr(b, k)
    ref.use_f = True
    mat = sim._material()
    if eps_soft is not None:
        mat = mat._replace(eps_soft=eps_soft)
    mat = mat._replace(soft_law=law)  # 1: MC2010's bilinear softening in both kernels
    for _ in range(3):
        _contact_pass(ref.record(), 0, nb, sim._particles(), sim.dt, mat)
        _bond_pass(b.record(), sim._particles(), sim.dt, mat)
    for k in names:
        np.testing.assert_array_equal(getattr(b, k), getattr(ref, k), err_msg=k)
    np.testing.assert_array_equal(b.out, ref.out)
    assert np.any(ref.omega > 0) and np.any(ref.eps_tpl != 0)  # damage and slip were exercised
    assert np.any(ref.sig_n < 0) and np.any(ref.sig_n > 0)
    if eps_soft is not None:
        assert np.any(ref.eps_npl != 0)  # softening in compression was exercised


def test_bond_state_reads_are_copies_and_writes_go_through_set():
    """The bonds' state reads as plain arrays; writing into one in place fails loudly instead of
    changing a copy; set() writes the blocked storage (padding left alone)."""
    pos, rad = lattice(5, 4, 3, jitter=0.15 * R, seed=7)
    sim = Simulation(pos, rad, P, threads=1)
    b = sim.bonds
    nb = len(b)
    assert b.kappa.shape == (nb,) and b.nrm.shape == (nb, 3)
    with pytest.raises(ValueError, match="read-only"):
        b.kappa[0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        b.eps_t[:] = 0.0
    v = np.arange(nb, dtype=float)
    b.set("kappa", v)
    np.testing.assert_array_equal(b.kappa, v)
    t = np.arange(3 * nb, dtype=float).reshape(nb, 3)
    b.set("eps_tpl", t)
    np.testing.assert_array_equal(b.eps_tpl, t)
    from dem.kernels.bond_blocks import BLOCK, ROWS
    if nb % BLOCK:
        assert not np.any(b.buf[-1, ROWS.index("kappa"), nb % BLOCK:])  # the padding of the last block
    np.testing.assert_allclose(b.inv_L0, 1.0 / b.L0, rtol=0, atol=0)
    with pytest.raises(AttributeError):
        b.no_such_field


def test_contact_whose_spheres_flew_apart_is_dropped_not_fatal():
    """A non-cohesive contact whose spheres separate by more than the skin between two Verlet
    builds (fragments after an unstable failure) is dropped and counted, the run goes on."""
    from dem.model.cpm import CpmParams
    from dem.model.simulation import Simulation

    r = 0.005
    sim = Simulation([[0.0, 0.0, 0.0], [2 * r + 2e-5, 0.0, 0.0]], r, CpmParams(interaction_radius=1.0), skin=1e-4)
    assert sim.n_bonds == 0
    sim.set_velocities([[0.05, 0.0, 0.0], [-0.05, 0.0, 0.0]])
    for _ in range(200):
        sim.run(1)
        if sim.cands.active.any():
            break
    assert sim.cands.active.any(), "the spheres never came into contact"
    sim.pos[1, 0] += 10 * r  # internal arrays: one sphere jumps far away
    sim._rebuild_verlet()
    assert sim.n_contacts_dropped == 1
    sim.run(5)


# ---------------------------------------------------------------------------- per-bond strength
def _pulled_pairs(factors, v=0.02, steps=3000, sigma_t_factor=None):
    """Independent two-sphere bonds along x (far apart in y), each pulled at speed v; per-bond
    factors on ε0.  Three pairs: bonds 0-1 go through the two-bond kernel, bond 2 through the
    single-contact pass.  Returns the bond index of each pair and per-step (d, σN, ω) rows."""
    L0 = 2.02 * R
    pos = []
    for k in range(len(factors)):
        pos += [[0.0, 10 * R * k, 0.0], [L0, 10 * R * k, 0.0]]
    sim = Simulation(pos, R, P, damping=0.2)
    pairs = [tuple(p) for p in sim.bond_pairs]
    assert len(pairs) == len(factors)
    bond_of = [pairs.index((2 * k, 2 * k + 1)) for k in range(len(factors))]
    f = np.empty(len(factors))
    f[bond_of] = factors
    fs = None
    if sigma_t_factor is not None:
        fs = np.empty(len(factors))
        fs[bond_of] = sigma_t_factor
    sim.set_bond_strength(f, fs)
    sim.add_group(PrescribedGroup([2 * k for k in range(len(factors))], (1, 0, 0), [0.0], [0.0], dofs="xyz"))
    sim.add_group(PrescribedGroup([2 * k + 1 for k in range(len(factors))], (1, 0, 0), [0.0], [v], dofs="xyz",
                                  update_every=1))
    rows = []
    prev = {"x": sim.positions.copy()}

    def cb(s):
        bs = s.bond_state()
        x = prev["x"]
        d = [float(np.linalg.norm(x[2 * k + 1] - x[2 * k])) for k in range(len(factors))]
        rows.append((d, bs["sigma_n"][bond_of].copy(), bs["omega"][bond_of].copy()))
        prev["x"] = s.positions.copy()
    sim.run(steps, callback=cb, every=1)
    return sim, bond_of, rows, L0


def test_bond_strength_factor_scales_peak_and_damage_law():
    """A bond with ε0 factor f peaks at f·E·ε0·A and follows the damage law in κ/(f ε0), checked
    against the closed form ω = 1 − (fε0/κ) exp(−(κ − fε0)/(f εf)) at every step, in both
    contact kernels (the pair with f = 1 is the plain law)."""
    factors = [0.6, 1.0, 1.7]
    sim, bond_of, rows, L0 = _pulled_pairs(factors)
    A = math.pi * R * R
    for k, f in enumerate(factors):
        pk = P.__class__(**{**P.as_dict(), "eps0": f * P.eps0})  # the material a factor-f bond should see
        kappa = 0.0
        smax = 0.0
        for d, sn, w in rows:
            e = (d[k] - L0) / L0
            kappa = max(kappa, e)
            we = omega_analytic(kappa, pk)
            assert w[k] == pytest.approx(we, rel=1e-9, abs=1e-13)
            assert sn[k] == pytest.approx((1 - (we if e > 0 else 0.0)) * P.young * e, rel=1e-9, abs=1e-3)
            smax = max(smax, sn[k])
        assert kappa > 5 * f * P.eps0  # well into softening
        # the peak of (1 - ω(κ)) E κ is E·fε0 at κ = fε0; sampled every step of Δε = v dt / L0
        de = 0.02 * sim.dt / L0
        assert smax * A == pytest.approx(f * P.young * P.eps0 * A, rel=2 * de / (f * P.eps0) + 1e-9)
    # peaks in proportion to the factors
    assert max(r[1][0] for r in rows) / max(r[1][1] for r in rows) == pytest.approx(0.6, rel=2e-3)


def test_bond_cohesion_factor_scales_shear_yield():
    """Sheared bonds (rotations blocked) yield at |σT| = f_c·c0 − σN·tanφ (Mohr–Coulomb with the
    bond's own cohesion; ω = 0 throughout, σN from the small geometric stretch)."""
    L0 = 2.02 * R
    fcs = [0.5, 1.0, 1.5]
    pos = []
    for k in range(3):
        pos += [[0.0, 0.0, 10 * R * k], [L0, 0.0, 10 * R * k]]
    sim = Simulation(pos, R, P, damping=0.2)
    pairs = [tuple(p) for p in sim.bond_pairs]
    bond_of = [pairs.index((2 * k, 2 * k + 1)) for k in range(3)]
    fc = np.empty(3)
    fc[bond_of] = fcs
    sim.set_bond_strength(None, fc)
    sim.blocked[:] |= np.int8(8 | 16 | 32)
    sim.add_group(PrescribedGroup([0, 2, 4], (0, 1, 0), [0.0], [0.0], dofs="xyz"))
    sim.add_group(PrescribedGroup([1, 3, 5], (0, 1, 0), [0.0], [0.01], dofs="xyz", update_every=1))
    # shear strain to yield c0·1.5/G = 8.75e-4 -> u = 8.9 µm; run to 3× that
    n = int(3 * 1.5 * P.sigma_t / P.shear_modulus * L0 / (0.01 * sim.dt))
    sim.run(n)
    bs = sim.bond_state()
    st = np.linalg.norm(bs["sigma_t"], axis=1)
    for k, f in enumerate(fcs):
        b = bond_of[k]
        assert bs["omega"][b] == 0.0
        assert st[b] == pytest.approx(f * P.sigma_t - bs["sigma_n"][b] * P.tan_phi, rel=1e-6)


def test_unit_bond_factors_are_bit_identical_and_bad_factors_refused():
    """Factors of exactly 1 (set explicitly) give the same bits as a run without them; a factor
    of the wrong shape or not > 0 is refused by name."""
    pos, rad = lattice(6, 3, 3, jitter=0.12 * R, seed=5)

    def run(set_ones):
        sim = Simulation(pos, rad, P, threads=1)
        if set_ones:
            sim.set_bond_strength(np.ones(sim.n_bonds), np.ones(sim.n_bonds))
        top = np.nonzero(pos[:, 0] > pos[:, 0].max() - R)[0]
        bot = np.nonzero(pos[:, 0] < pos[:, 0].min() + R)[0]
        sim.add_group(PrescribedGroup(bot, (1, 0, 0), [0.0], [0.0], dofs="xyz"))
        sim.add_group(PrescribedGroup(top, (1, 0, 0), [0.0], [0.05], dofs="xyz", update_every=1))
        sim.run(2500)
        return sim
    a, b = run(False), run(True)
    assert a.bond_state()["kappa"].max() > 3 * P.eps0  # the run cracked
    for name in ("pos", "vel", "angvel"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    np.testing.assert_array_equal(a.bonds.omega, b.bonds.omega)
    with pytest.raises(SolverError, match="eps0_factor"):
        a.set_bond_strength(np.ones(a.n_bonds - 1))
    with pytest.raises(SolverError, match=r"sigma_t_factor\[0\]"):
        a.set_bond_strength(None, np.zeros(a.n_bonds))


def test_pre_damaged_bond_gets_the_history_of_its_damage():
    """set_bond_damage(ω): the bond's κ is set so that ω(κ) = ω with the bond's own ε0 factor
    (closed form of the damage law); ω outside [0, 1) is refused.  (What ω does to σN is the CPM
    law's, checked by test_two_sphere_tension_unload_reload_to_failure.)"""
    sim = Simulation([[0, 0, 0], [2.02 * R, 0, 0]], R, P)
    sim.set_bond_strength([0.8])
    sim.set_bond_damage([0.4])
    pk = P.__class__(**{**P.as_dict(), "eps0": 0.8 * P.eps0})
    assert omega_analytic(sim.bonds.kappa[0], pk) == pytest.approx(0.4, rel=1e-9)
    with pytest.raises(SolverError, match="omega"):
        sim.set_bond_damage([1.0])
