"""A scheme slots in from outside the package: a method written here, against the documented
interface (``sphstudy.runner.loop.Method``) and the core's compiled pieces, registered with
one line and run through ``sphstudy.run`` like the built-in ones."""
import numba
import numpy as np
import pytest

import sphstudy
from sphstudy.core.eos import tait
from sphstudy.core.lists import maybe_rebuild, refresh
from sphstudy.core.pairs import F_COMPUTE, pair_rates
from sphstudy.methods import METHODS, register
from sphstudy.runner import guard
from sphstudy.runner.loop import Method


@numba.njit
def _euler_steps(n_steps, dt, fluid, lists, domain, phys, c, skin):
    """Explicit-Euler WCSPH: every rate (3.8), (3.12), (3.13) at x^n from one pair pass,
    then x, u and rho advanced by dt each (Tait (4.1) for p)."""
    n = fluid.pos.shape[0]
    acc = np.zeros((n, 2))
    drho = np.zeros(n)
    for _ in range(n_steps):
        lists, _ = maybe_rebuild(False, fluid, (), (), lists, domain, phys.h, skin, False)
        tait(fluid.rho, fluid.p, n, phys.rho0, c, 7.0)
        refresh(fluid.pos, fluid.vel, fluid.rho, fluid.p, n, lists, domain)
        pair_rates(lists, n, phys, drho, acc, f_mode=F_COMPUTE, continuity=True,
                   viscous=True, pressure=True, diffusion=None, uniform_mass=phys.uniform_mass)
        for i in range(n):
            for d in range(2):
                fluid.pos[i, d] += dt * fluid.vel[i, d]
                fluid.vel[i, d] += dt * acc[i, d]
            fluid.rho[i] += dt * drho[i]
    tait(fluid.rho, fluid.p, n, phys.rho0, c, 7.0)
    status = guard.check(fluid.pos, fluid.vel, fluid.rho, fluid.m, n, domain.lo, domain.hi,
                         domain.periodic, phys.rho0, 0.2, 1e300)
    return lists, status, n_steps


class ExplicitEuler(Method):
    """The least a scheme must say: its state, its signal speed and how it advances."""

    def setup(self, sim):
        return {"c": sim.prm["c_factor"] * sim.scene.U, "calls": 0}

    def signal_speed(self, sim):
        return sim.method_state["c"]

    def advance(self, sim, n_steps, dt):
        st = sim.method_state
        st["calls"] += 1
        sim.lists, status, done = _euler_steps(n_steps, dt, sim.fluid, sim.lists, sim.domain,
                                               sim.physics, st["c"], sim.skin)
        return status, done

    def attributes(self, sim):
        return {"advance_calls": sim.method_state["calls"]}


@pytest.fixture
def euler():
    register("euler", ExplicitEuler())
    yield
    METHODS.pop("euler")


def test_a_method_registered_from_outside_runs_through_run(euler):
    """Explicit Euler on the start-up Couette flow (6.5): it runs to the end through the
    shared loop (schedule, samples, profiles, attributes), the particles follow the exact
    solution as closely as the built-in second-order KDK at the same steps (the viscous
    time scale dominates), and the plan and the output name the new method."""
    args = dict(t_end=0.05, t_out="0.02,0.05", threads=1)
    ds = sphstudy.run("couette", "euler", 400, **args)
    ref = sphstudy.run("couette", "wcsph", 400, integrator="kdk", **args)
    assert ds.attrs["status"] == "completed" and ds.attrs["method"] == "euler"
    assert ds.attrs["n_steps"] == ref.attrs["n_steps"] > 100     # the same CFL steps
    assert ds.attrs["advance_calls"] == len(ds["t_sample"]) - 1      # one call per interval
    assert list(ds["t_out"].values) == [0.02, 0.05]
    assert 0.0 < ds.attrs["max_error"] < 1.5 * ref.attrs["max_error"] + 2e-3
    assert not np.array_equal(ds["u"].values, ref["u"].values)   # another scheme's result
    assert sphstudy.plan("couette", "euler", 400, t_end=0.05)["n_steps"] == ds.attrs["n_steps"]


def test_an_unregistered_method_is_refused_by_name():
    with pytest.raises(sphstudy.runner.params.ParameterError, match="unknown method 'euler'"):
        sphstudy.run("couette", "euler", 400, t_end=0.01)
