"""Neighbour lists against brute force; the list-free grid sums against a gather over a
node list; kernel gradients kept for a second pass; and the Verlet skin rule: lists built
without a skin give the same flow (to round-off) as lists with one."""
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sphstudy.core.pairs import F_COMPUTE, F_LOAD, F_STORE, kernel_sums, pair_rates
from sphstudy.core.kernel import SIGMA
from sphstudy.core.cells import FULL, HALF, POINTS, cell_order, neighbour_list, row_members
from sphstudy.methods.poisson import grid_sums
from sphstudy.runner.params import resolve
from sphstudy.runner.loop import Simulation

LISTS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _brute(qpos, nq, pos, rc, mode):
    """The partners within rc of each query, as sets (the order of the list's rows is
    checked by the halving in the test below)."""
    d2 = ((qpos[:nq, None, :] - pos[None, :, :]) ** 2).sum(-1)
    rows = []
    for i in range(nq):
        j = np.flatnonzero(d2[i] < rc * rc)
        if mode == FULL:
            j = j[j != i]
        elif mode == HALF:
            j = j[j > i]
        rows.append(set(j.tolist()))
    return rows


@LISTS
@given(st.integers(5, 150), st.integers(0, 2**31 - 1), st.booleans(), st.booleans())
def test_lists_are_the_brute_force_pairs(n, seed, cell_sorted, with_ghosts):
    """Every mode lists exactly the pairs within rc, for queries in any order and for
    cell-sorted ones (where HALF skips the fluid of lower cells); each FULL and HALF row
    holds its fluid partners first, up to mid; HALF is FULL with the partners j <= i
    struck out, in the same order."""
    rng = np.random.default_rng(seed)
    rc = rng.uniform(0.05, 0.4)
    fluid = rng.random((n, 2))
    if cell_sorted:      # as verlet sorts them, on the grid neighbour_list bins with
        fluid = fluid[cell_order(fluid, n, -rc, -rc, 1 + rc, 1 + rc, rc)]
    extra = rng.uniform(-rc, 1 + rc, (rng.integers(0, 40) if with_ghosts else 0, 2))
    pos = np.vstack([fluid, extra])
    box = (-rc, -rc, 1 + rc, 1 + rc)
    rows = {}
    for mode in (FULL, HALF):
        start, idx, mid = neighbour_list(pos, n, pos, len(pos), *box, rc, mode)
        rows[mode] = [idx[start[i]:start[i + 1]] for i in range(n)]
        assert [set(r.tolist()) for r in rows[mode]] == _brute(pos, n, pos, rc, mode)
        for i in range(n):
            assert start[i] <= mid[i] <= start[i + 1]
            assert np.all(idx[start[i]:mid[i]] < n) and np.all(idx[mid[i]:start[i + 1]] >= n)
    for i, (full, half) in enumerate(zip(rows[FULL], rows[HALF])):
        assert np.array_equal(full[full > i], half)
    nodes = rng.random((17, 2))
    start, idx, _ = neighbour_list(nodes, 17, pos, len(pos), *box, rc, POINTS)
    assert ([set(idx[start[q]:start[q + 1]].tolist()) for q in range(17)]
            == _brute(nodes, 17, pos, rc, POINTS))


@pytest.mark.slow
@LISTS
@given(st.integers(5, 300), st.integers(0, 2**31 - 1), st.integers(2, 12), st.booleans())
def test_grid_sums_are_the_node_gather(n, seed, ng, moved):
    """poisson.grid_sums (no list) gives kernel_sums over a node list: for the fluid alone
    (the ghosts weighted 0) to the last bit on the positions the fluid was sorted at, to
    round-off once the particles have moved (less than half the skin) and with the
    ghosts weighted; its kernel-gradient moments are the brute-force sums."""
    rng = np.random.default_rng(seed)
    h = rng.uniform(0.02, 0.3)
    rc = 2 * h + rng.uniform(0.0, 0.5) * h
    box = (-rc, -rc, 1 + rc, 1 + rc)
    fluid = rng.random((n, 2))
    fluid = fluid[cell_order(fluid, n, *box, rc)]
    ghosts = rng.uniform(-rc, 1 + rc, (rng.integers(0, 30), 2))
    pos = np.vstack([fluid, ghosts])
    cells = row_members(pos, len(pos), *box, rc)
    if moved:
        step = rng.normal(size=pos.shape)
        pos += step * (0.49 * (rc - 2 * h) / np.linalg.norm(step, axis=1))[:, None]
    g = (np.arange(ng) + 0.5) / ng
    gx, gy = np.meshgrid(g, g)
    nodes = np.column_stack([gx.ravel(), gy.ravel()])
    weight = rng.uniform(0.5, 1.5, len(pos))
    values = rng.normal(size=(len(pos), 2))
    start, idx, _ = neighbour_list(nodes, len(nodes), pos, len(pos), *box, rc, POINTS)
    fluid_only = weight.copy()
    fluid_only[n:] = 0.0
    ref0, ref = kernel_sums(nodes, len(nodes), start, idx, pos, fluid_only, values, h)
    s0, s, _ = grid_sums(nodes, ng, ng, pos, cells, box[1], rc, fluid_only, values,
                         h, moments=False)
    if moved:
        assert np.allclose(s0, ref0, rtol=1e-13, atol=1e-13 * ref0.max())
        assert np.allclose(s, ref, rtol=1e-13, atol=1e-13 * np.abs(ref).max())
    else:
        assert np.array_equal(s0, ref0) and np.array_equal(s, ref)
    all0, _ = kernel_sums(nodes, len(nodes), start, idx, pos, weight, values, h)
    s0, _, mom = grid_sums(nodes, ng, ng, pos, cells, box[1], rc, weight, values, h,
                           moments=True)
    assert np.allclose(s0, all0, rtol=1e-13, atol=1e-13 * all0.max())
    d = nodes[:, None, :] - pos[None, :, :]                 # r_qb
    r = np.linalg.norm(d, axis=2)
    fw = weight * np.where(r < 2 * h,
                           -5 * SIGMA / h ** 4 * np.clip(1 - r / (2 * h), 0, None) ** 3, 0)
    brute = np.stack([(fw * np.einsum("qbc,bc->qb", d, values)).sum(1),
                      (fw * d[..., 0]).sum(1), (fw * d[..., 1]).sum(1)], axis=1)
    assert np.allclose(mom, brute, rtol=1e-11, atol=1e-11 * np.abs(brute).max())


def test_kept_kernel_gradients_give_the_same_sums():
    """A pass that reads back the kernel gradients kept by the pass before it (F_STORE then
    F_LOAD, as an ISPH step does at fixed positions) adds up what computing them gives, to
    round-off (the loop is compiled with reassociation: a computed F may be multiplied in
    another order than a loaded one); keeping them changes nothing (bitwise); without the
    kept values it would read NaN."""
    sim = _sim("isph", {}, steps=30)
    lists, n = sim.lists, sim.n
    lists.all.p[:] = np.random.default_rng(1).random(len(lists.all.p))    # pressures to sum

    def rates(f_mode, viscous):
        """The viscous or the pressure term alone."""
        acc = np.zeros((n, 2))
        pair_rates(lists, n, sim.physics, np.zeros(0), acc, f_mode=f_mode,
                   continuity=False, viscous=viscous, pressure=not viscous, diffusion=None,
                   uniform_mass=sim.uniform_mass)
        return acc

    lists.slots.f[:] = np.nan
    assert np.array_equal(rates(F_STORE, True), rates(F_COMPUTE, True))
    computed = rates(F_COMPUTE, False)
    assert np.abs(computed).max() > 0
    loaded = rates(F_LOAD, False)
    assert np.all(np.isfinite(loaded))
    assert np.allclose(loaded, computed, rtol=1e-13, atol=1e-13 * np.abs(computed).max())


FAST_WCSPH = {"dt_mode": "cfl", "dt_factor": 1.6, "c_factor": 5}


def _sim(method, opts, skin=None, steps=0):
    sc, side, prm = resolve("cavity", method, 400, opts)
    sim = Simulation(sc, method, side, prm)
    sim.dt = sim.time_step()
    sim.skin = sim.verlet_skin(sim.dt) if skin is None else skin * sim.h
    sim.method.prime(sim)
    sim.method.advance(sim, steps, sim.dt)
    return sim


def test_skin_rule():
    """No skin where the cap binds and every sum is taken at the checked positions (ISPH,
    AB3); KDK keeps its skin (its first pass is at mid-step positions)."""
    isph = _sim("isph", {"dt": 0.02})                            # 8 U dt = 3.2 h
    ab3 = _sim("wcsph", {**FAST_WCSPH, "integrator": "ab3"})     # 8 U dt = 0.53 h
    kdk = _sim("wcsph", {**FAST_WCSPH, "integrator": "kdk"})
    paper = _sim("wcsph", {})                                    # 8 U dt = 0.0052 h
    assert isph.skin == 0.0 and ab3.skin == 0.0
    assert kdk.skin == pytest.approx(0.5 * kdk.h)
    assert paper.skin > 0.0 and paper.skin == pytest.approx(paper.prm["skin_factor"] * paper.h)


@pytest.mark.parametrize("method, opts", [
    ("isph", {"dt": 0.02}),
    ("wcsph", {**FAST_WCSPH, "integrator": "ab3"})])
def test_lists_without_skin_give_the_same_flow(method, opts):
    """The same run with the rule's skin (0: a rebuild at every step a particle has moved)
    and with a skin of h/2 (rebuilds every few steps): a missed pair would show at O(1),
    a different summation order only at round-off."""
    steps = 150
    a = _sim(method, opts, steps=steps)
    b = _sim(method, opts, skin=0.5, steps=steps)
    assert a.skin == 0.0
    fa, fb = a.fluid, b.fluid
    va = fa.vel[np.argsort(fa.pid)]
    vb = fb.vel[np.argsort(fb.pid)]
    assert np.abs(va).max() > 1e-3                 # the flow has started
    assert np.allclose(va, vb, rtol=0, atol=1e-9 * np.abs(va).max())
    assert np.allclose(fa.pos[np.argsort(fa.pid)], fb.pos[np.argsort(fb.pid)], rtol=0,
                       atol=1e-12)


@pytest.mark.parametrize("integrator", ["ab3", "kdk"])
def test_wcsph_steps_allocate_nothing_between_rebuilds(integrator):
    """No per-step allocation in the WCSPH step loops (numba's NRT counters): a call of 21
    steps allocates as much as a call of one step (its arguments and results), with no
    list rebuild between (the paper's dt: a list serves ~80 steps at N = 400)."""
    import numba.core.runtime._nrt_python as nrt
    sim = _sim("wcsph", {"integrator": integrator}, steps=2)
    counts = []
    nrt.memsys_enable_stats()
    try:
        for steps in (1, 21):
            ref = sim.fluid.pos_ref.copy()
            before = nrt.memsys_get_stats_alloc()
            sim.method.advance(sim, steps, sim.dt)
            counts.append(nrt.memsys_get_stats_alloc() - before)
            assert np.array_equal(sim.fluid.pos_ref, ref)      # no rebuild in between
    finally:
        nrt.memsys_disable_stats()
    assert counts[0] > 0 and counts[1] == counts[0]
