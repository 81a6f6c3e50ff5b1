"""The run parameters: their one table (default, meaning; ``sphstudy params`` prints it),
what each accepts, and their validation (one ``ParameterError`` naming the key)."""
import difflib
import math
import operator

from ..flows.scenes import SCENES
from ..methods import METHODS
from .loop import CORNERS, MAX_SKIN, VISCOUS, Scales, planned_steps

# Every parameter: (default, meaning). The defaults are the paper's scheme. h/dx is not
# stated in the paper; 2.0 reproduces its Couette density RMS (~0.7 permil, Fig. 5) -- see
# docs/architecture.md for the measurements behind it. `sphstudy params` prints this table.
PARAMETERS = {
    "h_factor": (2.0, "smoothing length h / particle spacing dx"),
    "c_factor": (10.0, "WCSPH, EDAC and TVF sound speed c / U (paper: c >= 10 max|u|)"),
    "gamma": (7.0, "Tait exponent of (4.1)"),
    "rho0": (1.0, "reference density"),
    "eta2_factor": (0.01, "eta^2 / h^2 in the viscous term (3.13)"),
    "viscous": ("cleary", "viscous term: cleary, (3.13) of the paper; morris, Morris et al. "
                          "(1997)"),
    "viscous_normalise": (False, "scale the viscous operator to be exact for quadratics on "
                                 "the lattice"),
    "density": ("continuity", "WCSPH density: continuity (3.8) or summation (3.9)"),
    "edac_alpha": (0.5, "EDAC pressure diffusivity nu_e = alpha h c / 8 (Ramachandran & Puri "
                        "2019)"),
    "edac_tvf": (False, "EDAC in its transport-velocity form (Ramachandran & Puri 2019 for "
                        "flows without a free surface; PySPH's EDAC there)"),
    "tvf_background": (1.0, "TVF (and edac_tvf) background pressure p_b / (rho0 c^2) of the "
                            "transport velocity (Adami et al. 2013; PySPH's examples: 1)"),
    "integrator": ("auto", "WCSPH and EDAC: kdk (two pair passes per step), ab3 (one), auto (ab3 "
                           "where stable with margin 2, e.g. the paper's cavity dt; else kdk)"),
    "corner": ("paper", "velocity of the corner images: paper, (5.2) as printed; lid, exact "
                        "on the moving lid"),
    "Re": (None, "Reynolds number (None: the scene's)"),
    "t_end": (None, "end time (None: the scene's)"),
    "t_out": (None, "profile output times, comma-separated (None: the scene's); t_end is "
                    "always one"),
    "dt": (None, "fixed time step; overrides dt_mode"),
    "dt_mode": ("paper", "paper (the paper's dt where it gives one, else cfl) or cfl"),
    "dt_factor": (1.0, "dt / the CFL dt, in cfl mode"),
    "cfl": (0.25, "dt <= cfl h / (c + U) (WCSPH) or cfl h / U (ISPH)"),
    "visc_cfl": (None, "dt <= visc_cfl h^2 / nu (None: the viscous operator's, 0.03 or "
                       "0.125)"),
    "skin_factor": (0.05, "Verlet skin / h (speed only: results do not depend on it)"),
    "n_samples": (100, "time-series samples between 0 and t_end"),
    "poisson_solver": ("spectral", "ISPH grid solver: spectral (exact, fast) or sor (the "
                                   "paper's iterative one)"),
    "poisson_tol": (1e-6, "SOR (isph) and conjugate-gradient (isph_pps) relative-residual "
                          "tolerance"),
    "poisson_max_iter": (20000, "SOR / conjugate-gradient iteration cap (hits are counted in "
                                "poisson_cap_hits)"),
    "iisph_omega": (0.15, "IISPH relaxed-Jacobi factor (Ihmsen et al. 2014: 0.5, which "
                          "diverges at h = 2 dx)"),
    "iisph_tol": (1e-3, "IISPH: iterate until the mean |rho / rho_rest - 1| is below this"),
    "iisph_max_iter": (100, "IISPH iteration cap per step (hits: iisph_cap_hits)"),
    "iisph_solver": ("jacobi", "IISPH pressure solver: jacobi, Ihmsen et al.'s relaxed "
                               "Jacobi; cg, conjugate gradients on the same system"),
    "pps_laplacian": ("paper", "isph_pps Laplacian: paper, the form of (3.13) (Cummins & "
                               "Rudman 1999); consistent, scaled to be exact for quadratics "
                               "on the lattice"),
    "sor_omega": (0.0, "SOR over-relaxation (0: the optimum for the grid)"),
    "delta": (0.0, "WCSPH delta-SPH density diffusion coefficient (0.1 typical; 0: off; "
                   "needs density=continuity)"),
    "shifting": (0.0, "particle shifting, D = shifting h U dt (2 typical; 0: off)"),
    "xsph": (0.0, "WCSPH XSPH drift smoothing epsilon (Monaghan 1989; 0.5 PySPH's WCSPH "
                  "scheme; 0: off)"),
    "density_correction": (0.0, "ISPH Pozorski-Wawrenczuk density source, relaxation per "
                                "step (0: off)"),
    "isph_divergence": ("sph", "ISPH source of (4.7): sph, (3.8) at the nodes over fluid and "
                               "ghosts; grid, face balance of Shepard node velocities"),
    "isph_gradient": ("sph", "ISPH correction (4.5): sph, (3.12) of p; grid, the grid's face "
                             "gradients"),
    "shift_correct": (False, "ISPH shifting: re-interpolate the velocity to the shifted "
                             "position, u += dr . grad u (Lind et al. 2012)"),
    "background_pressure": (0.0, "p_b / (rho0 U^2): ISPH with the sph gradient and "
                                 "isph_pps add it above min p; IISPH solves for p + p_b"),
    "grid_factor": (0.5, "Poisson grid nodes per side / particles per side (0.5: N/4 nodes)"),
    "wall_reflect": (True, "the wall safety net: mirror back a particle that stepped through a "
                           "wall (off: the run stops there, 'particle outside the domain')"),
    "wall_force": (0.0, "Monaghan (1994) Lennard-Jones wall force, D / U^2 (1 typical; 0: "
                        "off), on top of the ghost images"),
    "wall_force_reach": (0.5, "the wall force's reach r0 / dx (0.5: the lattice's first row "
                              "feels none)"),
    "rho_dev_max": (0.2, "guard: the run stops once |rho/rho0 - 1| exceeds this (WCSPH, "
                         "TVF: the density is what their state equation reads; EDAC's is "
                         "no state, and its runs are stopped by the other checks)"),
    "ke_factor": (4.0, "guard: the run stops once E exceeds this times M U^2 / 2"),
    "stop_at_steady": (0.0, "end once the steady-state indicator (the slope of E over the "
                            "last 10 % of t_end, over E) has stayed below this for 10 % of "
                            "t_end (0: run to t_end)"),
    "snapshots": (False, "store the particle state (x, y, u, v, rho, p) at every output time "
                         "as x_out ... p_out (t_out, particle), for animations and "
                         "sphstudy export"),
    "jitter": (0.0, "initial lattice perturbed by up to this times dx in x and y, uniformly "
                    "(0: the lattice; a tiny value, e.g. 1e-6, makes a realisation of an "
                    "ensemble)"),
    "seed": (0, "seed of the jitter's random numbers (numpy default_rng)"),
    # one by default: a second thread buys little on an idle machine and costs more than it
    # gives when another process holds a core (docs/output.md, Threads)
    "threads": (1, "numba threads (0: all cores); results are bitwise the same on any "
                   "number"),
    "variant": ("paper", "name of the option set (a label in the output, no physics)"),
}
DEFAULTS = {key: default for key, (default, _) in PARAMETERS.items()}
BOOLEAN = {"viscous_normalise", "snapshots", "wall_reflect", "edac_tvf", "shift_correct"}
CHOICES = {"viscous": tuple(VISCOUS), "density": ("continuity", "summation"),
           "corner": tuple(CORNERS), "dt_mode": ("paper", "cfl"),
           "poisson_solver": ("spectral", "sor"), "isph_divergence": ("grid", "sph"),
           "isph_gradient": ("grid", "sph"), "integrator": ("auto", "kdk", "ab3"),
           "pps_laplacian": ("paper", "consistent"), "iisph_solver": ("jacobi", "cg")}
INTEGER = {"n_samples", "poisson_max_iter", "threads", "seed", "iisph_max_iter"}
# The parameters that do something for one method only. Given to the other method with a
# value other than its default, one is refused (``resolve``): it would do nothing there, yet
# be recorded in the output as if it had. ``sphstudy params`` marks them.
ONLY = {"wcsph": ("c_factor", "gamma", "density", "integrator", "delta", "rho_dev_max",
                  "shifting", "xsph"),
        "edac": ("c_factor", "integrator", "edac_alpha", "shifting", "edac_tvf",
                 "tvf_background"),
        "tvf": ("c_factor", "tvf_background", "rho_dev_max"),
        "iisph": ("iisph_omega", "iisph_tol", "iisph_max_iter", "iisph_solver", "shifting",
                  "background_pressure"),
        "isph_pps": ("poisson_tol", "poisson_max_iter", "pps_laplacian", "background_pressure",
                     "shifting"),
        "isph": ("poisson_solver", "poisson_tol", "poisson_max_iter", "sor_omega",
                 "density_correction", "isph_divergence", "isph_gradient",
                 "background_pressure", "grid_factor", "shifting", "shift_correct")}
# key -> the methods that read it (a key of no entry: every method)
METHOD_OF = {key: tuple(m for m, keys in ONLY.items() if key in keys)
             for keys in ONLY.values() for key in keys}
# The exact solution's series (``Scene.exact_terms``) at the first output: at most this
# many terms (~0.3 s per output time; Re = 1e10 took 4.7 s, Re = 1e308 would never end)
MAX_SERIES_TERMS = 10 ** 5
_POSITIVE = ((">", 0, ""),)
_NONNEGATIVE = ((">=", 0, ""),)
# The bounds of every numeric parameter: (comparison, value, why), the reason given where
# the bound is more than a sign
RANGES = {
    **dict.fromkeys(("c_factor", "gamma", "rho0", "t_end", "dt", "dt_factor", "cfl",
                     "visc_cfl", "skin_factor", "poisson_tol", "rho_dev_max", "ke_factor",
                     "edac_alpha", "tvf_background", "iisph_tol"),
                  _POSITIVE),
    **dict.fromkeys(("background_pressure", "stop_at_steady", "delta", "shifting",
                     "density_correction", "threads", "wall_force", "seed"), _NONNEGATIVE),
    "xsph": ((">=", 0, ""), ("<=", 1, "eps > 1 moves a particle past its neighbours' mean "
                                      "velocity")),
    "jitter": ((">=", 0, ""), ("<", 0.5, "a particle could leave its lattice cell, and the "
                                         "first row the cavity")),
    "wall_force_reach": ((">", 0, ""), ("<=", 2, "beyond 2 dx the force reaches into the "
                                                 "fluid's second row and pushes it at rest")),
    "eta2_factor": ((">", 0, "(3.13) divides by r^2 + eta^2, and r = 0 at a wall"),
                    ("<=", 1, "eta is a small regulariser: eta^2 = h^2 already changes the "
                              "operator")),
    # no upper bound on Re (1e9: a cavity at rest without viscosity, the stability tests);
    # the exact solution's series, which grows as sqrt(Re), is bounded in resolve()
    "Re": _POSITIVE,
    "h_factor": ((">=", 1, "below h = dx the support 2h holds almost no neighbours"),
                 ("<=", 10, "each particle would have over 1200 neighbours")),
    "grid_factor": ((">", 0, ""), ("<=", 8, "the grid would have 64 nodes per particle")),
    "poisson_max_iter": ((">", 0, ""), ("<=", 10 ** 9, "")),
    "iisph_max_iter": ((">=", 2, "the paper's least"), ("<=", 10 ** 6, "")),
    "iisph_omega": ((">", 0, ""), ("<", 1, "Jacobi under-relaxed: 1 and above diverge on a "
                                          "lattice")),
    "n_samples": ((">=", 1, ""), ("<=", 10 ** 6, "each sample ends a step and stores a row")),
    "sor_omega": ((">=", 0, ""), ("<", 2, "0 takes the optimum; SOR diverges for 2 and above")),
}
_COMPARE = {">": operator.gt, ">=": operator.ge, "<": operator.lt, "<=": operator.le}


MAX_PARTICLES = 10 ** 7


class ParameterError(ValueError):
    """Bad input; the message names the parameter."""


def convert(key, value):
    """Parse a --set string (or check a Python value) for parameter ``key``."""
    if key not in DEFAULTS:
        close = difflib.get_close_matches(str(key), DEFAULTS, n=3)
        hint = f"did you mean {' or '.join(close)}? " if close else ""
        raise ParameterError(f"unknown parameter '{key}' ({hint}sphstudy params lists "
                             "them all)")
    if key == "variant":
        if not (isinstance(value, str) and value.replace("_", "").isalnum()):
            raise ParameterError(f"variant must be a name of letters, digits and _, got {value!r}")
        return value
    if key in CHOICES:
        if value not in CHOICES[key]:
            raise ParameterError(f"{key} must be one of {', '.join(CHOICES[key])}, got {value!r}")
        return value
    if key in BOOLEAN:
        text = str(value).lower()
        if text not in ("true", "false", "1", "0", "yes", "no"):
            raise ParameterError(f"{key} must be true or false, got {value!r}")
        return text in ("true", "1", "yes")
    if value is None or (isinstance(value, str) and value.lower() == "none"):
        if DEFAULTS[key] is None:
            return None
        raise ParameterError(f"{key} needs a value")
    if key == "t_out":
        if isinstance(value, str):
            items = value.split(",")
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            items = [value]                 # one output time, t_out=0.01
        else:
            try:
                items = list(value)
            except TypeError:
                items = [None]              # refused below, in one line

        try:
            times = tuple(float(v) for v in items)
            if all(math.isfinite(t) for t in times):
                return times
        except (TypeError, ValueError):
            pass
        raise ParameterError(f"t_out must be finite numbers separated by commas, got "
                             f"{value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError, OverflowError):      # OverflowError: an int of 400 digits
        raise ParameterError(f"{key} must be a number, got {value!r}") from None
    if isinstance(value, bool) or not math.isfinite(number):
        raise ParameterError(f"{key} must be a finite number, got {value!r}")
    if key in INTEGER:
        if number != int(number):
            raise ParameterError(f"{key} must be an integer, got {value!r}")
        number = int(number)
    for op, bound, why in RANGES[key]:
        if not _COMPARE[op](number, bound):
            reason = f" ({why})" if why else ""
            raise ParameterError(f"{key} must be {op} {bound:g}{reason}, got {value!r}")
    return number


def allowed(key):
    """What parameter ``key`` accepts, in words (``sphstudy params``)."""
    if key in CHOICES:
        return " | ".join(CHOICES[key])
    if key in BOOLEAN:
        return "true | false"
    if key == "t_out":
        return "numbers, comma-separated"
    if key == "variant":
        return "letters, digits and _"
    bounds = ", ".join(f"{op} {bound:g}" for op, bound, _ in RANGES[key])
    kind = "integer" if key in INTEGER else "number"
    return f"{kind} {bounds}" + (" or none" if DEFAULTS[key] is None else "")


def applies(key):
    """'; METHOD only' (or 'METHOD, METHOD only') where not every method reads ``key``
    (``sphstudy params``), else ''."""
    return f"; {', '.join(METHOD_OF[key])} only" if key in METHOD_OF else ""


def applicable(method, params):
    """``params`` without the keys of the other method (the pipeline's ``params.all``,
    which sets keys for every run, passes each run only what its method reads)."""
    return {k: v for k, v in params.items() if reads(method, k)}


def reads(method, key):
    """Whether ``method`` reads parameter ``key``."""
    return method in METHOD_OF.get(key, (method,))


def particle_side(n):
    """Particles per side of the n-particle lattice; ParameterError unless n is a perfect
    square from 16 to MAX_PARTICLES (the command line, the config and the campaigns all
    check n here)."""
    if isinstance(n, bool) or (isinstance(n, float) and not n.is_integer()):
        raise ParameterError(f"n must be an integer, got {n!r}")
    try:
        n = int(n)
    except (TypeError, ValueError):
        raise ParameterError(f"n must be an integer, got {n!r}") from None
    side = math.isqrt(n) if n >= 0 else 0
    if n < 16 or side * side != n:
        raise ParameterError(f"n must be a perfect square >= 16, got {n}")
    if n > MAX_PARTICLES:
        raise ParameterError(f"n must be <= {MAX_PARTICLES:.0e} (each particle takes ~1 kB "
                             f"and ~0.2-0.7 us of one core per step), got {n}")
    return side


def resolve(scene, method, n, params):
    """Validated (scene object, particles per side, full parameter dict)."""
    if scene not in SCENES:
        raise ParameterError(f"unknown scene '{scene}' (known: {', '.join(SCENES)})")
    if method not in METHODS:
        raise ParameterError(f"unknown method '{method}' (known: {', '.join(METHODS)})")
    side = particle_side(n)
    sc = SCENES[scene]
    prm = dict(DEFAULTS)
    for key, value in params.items():
        prm[key] = convert(key, value)
    prm["Re"] = prm["Re"] or sc.Re
    prm["t_end"] = prm["t_end"] or sc.t_end
    t_out = prm["t_out"] if prm["t_out"] is not None else sc.t_out
    t_out = tuple(t for t in t_out if t <= prm["t_end"] + 1e-12)
    if prm["t_out"] is not None and len(t_out) < len(prm["t_out"]):
        raise ParameterError(f"t_out must not exceed t_end = {prm['t_end']:g}")
    if any(t < 0 for t in t_out):
        raise ParameterError("t_out must be >= 0")
    prm["t_out"] = tuple(sorted(set(t_out) | {prm["t_end"]}))
    reach = (2.0 + MAX_SKIN) * prm["h_factor"]      # the lists' 2h + skin, in dx
    if reach >= side:
        # the images across one wall cover one box width
        raise ParameterError(f"n = {side * side} ({side} per side) is too few for h_factor = "
                             f"{prm['h_factor']:g}: the kernel reach 2h + skin (up to "
                             f"{2.0 + MAX_SKIN:g} h) must stay within the box; take n >= "
                             f"{(math.floor(reach) + 1) ** 2}")
    if prm["integrator"] == "ab3" and prm["density"] == "summation":
        raise ParameterError("integrator=ab3 needs density=continuity (summation density "
                             "is a function of the positions, not a rate to integrate)")
    if prm["delta"] > 0.0 and prm["density"] == "summation":
        raise ParameterError("delta > 0 needs density=continuity (delta-SPH diffuses the "
                             "continuity rate; summation density has none)")
    if prm["dt_factor"] != DEFAULTS["dt_factor"]:
        fixed = ("dt is given" if prm["dt"] is not None else
                 "dt_mode=paper takes the paper's dt" if prm["dt_mode"] == "paper"
                 and sc.paper_dt.get(method) is not None else None)
        if fixed:
            raise ParameterError(f"dt_factor = {prm['dt_factor']:g} does nothing: {fixed} "
                                 "(dt_factor scales the CFL step of dt_mode=cfl)")
    if prm["shift_correct"] and not prm["shifting"]:
        raise ParameterError("shift_correct = true does nothing without shifting > 0 (no "
                             "particle is shifted)")
    if prm["seed"] and not prm["jitter"]:
        raise ParameterError(f"seed = {prm['seed']} does nothing without jitter > 0 (the "
                             "lattice is not perturbed)")
    for key in params:
        if not reads(method, key) and prm[key] != DEFAULTS[key]:
            readers = " and ".join(METHOD_OF[key])
            raise ParameterError(f"{key} does nothing for --method {method} (only "
                                 f"{readers} {'reads' if len(METHOD_OF[key]) == 1 else 'read'}"
                                 " it): leave it out")
    if sc.exact_terms is not None:
        t_first = min(t for t in prm["t_out"] if t > 0)
        terms = sc.exact_terms(t_first, sc.U * sc.L / prm["Re"])
        if terms > MAX_SERIES_TERMS:
            raise ParameterError(
                f"Re = {prm['Re']:g} with an output at t = {t_first:g}: the exact {sc.name} "
                f"solution there needs ~{terms:.2g} series terms, more than "
                f"{MAX_SERIES_TERMS:.0e} (take a smaller Re or a later first output)")
    if METHODS[method].plans_without_state:
        try:
            planned_steps(Scales(sc, method, side, prm))     # no particles: nothing allocated
        except ValueError as err:
            raise ParameterError(str(err)) from None
    return sc, side, prm
