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
velocity form are not taken here). The sound speed is c_factor U, as in WCSPH; no paper
time step (the scheme is not in the paper): the CFL limit.
"""
import numpy as np

from ..core.pairs import Diffusion
from .wcsph import WCSPH, State, Work


class EDAC(WCSPH):
    """EDAC (module docstring): WCSPH's loops with the pressure as the state."""

    edac = True

    def full_list(self, prm):
        return False

    def nu_edac(self, sim):
        """nu_e = alpha h c / 8, the pressure's diffusivity (R&P eq. 16)."""
        return sim.prm["edac_alpha"] * sim.h * self.signal_speed(sim) / 8.0

    def setup(self, sim):
        """No density update and no delta-SPH: the pressure diffusion instead; shifting as
        WCSPH's. The scene's initial pressure (Taylor-Green) is the initial state."""
        prm = sim.prm
        c = self.signal_speed(sim)
        return State(c=c, summation=False,
                     diffusion=Diffusion(2.0 * self.nu_edac(sim) / (c * c), True),
                     shift_coef=prm["shifting"] * sim.scene.U,
                     work=Work(np.zeros((sim.n, 2))))

    def attributes(self, sim):
        return {**super().attributes(sim), "edac_nu": self.nu_edac(sim)}
