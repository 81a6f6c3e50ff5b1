"""Entropically damped artificial compressibility (EDAC; Ramachandran & Puri 2019, Comput.
Fluids 179, 579): the pressure is a state of its own, evolved by

    dp/dt = -rho c^2 div u + nu_e lap p,        nu_e = alpha h c / 8   (R&P eqs. 8, 16)

instead of an equation of state: the damping term takes the acoustic energy (the entropy the
name refers to) out of the pressure field. Discretised on the pair loop of WCSPH:

    dp_a/dt = c^2 sum_b m_b u_ab . grad_a W_ab + nu_e 2 sum_b V_b (p_a - p_b) F_ab

(the continuity sum (3.8) times c^2, and the Laplacian of Brookshaw 1985, the
``pairs.Diffusion`` of the pressure with D = 2 nu_e / c^2: the pass's rate is dp/dt / c^2).
The momentum equation is WCSPH's, (3.12) and the viscous term, and so are the walls (ghost
images (5.1)-(5.2), the pressure copied) and the time integration (KDK, or AB3 where stable
with margin: ``WCSPH.choose_integrator``). The density stays rho0: the particle volumes are
those of the lattice, m / rho0 (R&P's "EDAC" for flows without a free surface; their
summation density, the subtraction of the mean neighbour pressure, and the transport-
velocity form are ``edac_tvf``'s). The sound speed is c_factor U, as in WCSPH; no paper
time step (the scheme is not in the paper): the CFL limit.

``edac_tvf: true`` runs instead R&P's form for flows without a free surface, the one the
peer PySPH's EDAC scheme takes there: summation density, the transport velocity and the
artificial stress of ``methods.tvf`` (background pressure ``tvf_background`` rho0 c^2), the
pressure evolved with the same two terms in Adami et al.'s pair weights and taken less its
neighbours' mean in the momentum equation (``tvf.EDAC_FORM``).
"""

from ..core.pairs import Diffusion
from .tvf import TVF
from .wcsph import WCSPH, State, new_work

TRANSPORT = TVF(edac=True)        # the loops of edac_tvf


class EDAC(WCSPH):
    """EDAC (module docstring): WCSPH's loops with the pressure as the state, or with
    ``edac_tvf`` the transport-velocity loops of ``methods.tvf``."""

    edac = True

    def full_list(self, prm):
        return TRANSPORT.full_list(prm) if prm["edac_tvf"] else super().full_list(prm)

    def sums_at_checked_positions(self, sim):
        return True if sim.prm["edac_tvf"] else super().sums_at_checked_positions(sim)

    def prime(self, sim):
        if sim.prm["edac_tvf"]:
            return TRANSPORT.prime(sim)
        return super().prime(sim)

    def advance(self, sim, n_steps, dt):
        if sim.prm["edac_tvf"]:
            return TRANSPORT.advance(sim, n_steps, dt)
        return super().advance(sim, n_steps, dt)

    def plan(self, sim):
        if sim.prm["edac_tvf"]:
            return {"c": self.signal_speed(sim), "integrator": "tvf"}
        return super().plan(sim)

    def nu_edac(self, sim):
        """nu_e = alpha h c / 8, the pressure's diffusivity (R&P eq. 16)."""
        return sim.prm["edac_alpha"] * sim.h * self.signal_speed(sim) / 8.0

    def setup(self, sim):
        """No density update and no delta-SPH: the pressure diffusion instead; shifting as
        WCSPH's. The scene's initial pressure (Taylor-Green) is the initial state."""
        prm = sim.prm
        if prm["edac_tvf"]:
            return TRANSPORT.setup(sim)
        c = self.signal_speed(sim)
        return State(c=c, summation=False,
                     diffusion=Diffusion(2.0 * self.nu_edac(sim) / (c * c), True),
                     shift_coef=prm["shifting"] * sim.scene.U,
                     work=new_work(sim.n))

    def attributes(self, sim):
        if sim.prm["edac_tvf"]:
            return {**TRANSPORT.attributes(sim), "integrator": "tvf"}
        return {**super().attributes(sim), "edac_nu": self.nu_edac(sim)}
