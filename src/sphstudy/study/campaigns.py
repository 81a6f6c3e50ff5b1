"""Studies beyond the paper as data: each campaign of config.yaml is a list of grids whose
list-valued entries are swept (cartesian product) over a base, giving one run per point.

    campaigns:
      stability:
        base: {scene: cavity, n: 1600, t_end: 10}
        grids:
          - {method: isph, dt_mode: cfl, dt_factor: [0.5, 1, 2, 4, 8]}

Keys of a point: ``scene``, ``method``, ``n``, ``variant`` (a named option set of
``variants:``, recorded in the output) and any ``sphstudy run --set`` parameter. A run is
named by its scene, method and N and by every list-valued key (a one-element list names a
run without sweeping it). A point whose parameters are exactly those of a run of the main
study (or of an earlier campaign) reuses that run's file.
"""
import itertools

from ..runner.params import (DEFAULTS, ParameterError, applicable, convert, particle_side,
                             resolve)
from ..flows.scenes import SCENES
from ..methods import METHODS

POINT_KEYS = ("scene", "method", "n", "variant")


def times_arg(times):
    """Output times as the comma-separated --set value: short (5, not 5.0) where that is
    exact, else every digit (0.1000001 must not become 0.1)."""
    def exact(t):
        short = f"{t:g}"
        return short if float(short) == t else repr(float(t))
    return ",".join(exact(t) for t in times)


def study_params(cfg, scene, method):
    """Every solver parameter of the main-study run (scene, method): config ``params``
    (all, then per method), the scene's times, dt mode and Poisson solver. Of ``params.all``
    a run takes only what its method reads (``params.applicable``): `sphstudy run` refuses a
    parameter of the other method, and ``all`` is for every run."""
    p = applicable(method, cfg["params"].get("all") or {})
    p.update(cfg["params"].get(method) or {})
    times = cfg["scenes"][scene]
    p["t_end"] = times["t_end"]
    p["t_out"] = times_arg(times["t_out"])
    p["dt_mode"] = cfg["dt_mode"]
    if cfg.get("dt") is not None:
        p["dt"] = cfg["dt"]
    if method == "isph":
        p["poisson_solver"] = cfg["poisson_solver"]
    return p


def checked(where, params):
    """convert() each key of a config parameter mapping (``params.X``, ``variants.X``, a
    campaign point); the ParameterError names ``where.key``. ``threads`` is refused: the
    workflow passes the top-level ``threads`` to every run as --threads, which overrides it."""
    for key, value in params.items():
        if key == "threads":
            raise ParameterError(f"{where}.threads: not settable here, the top-level threads "
                                 "key sets it for every run")
        try:
            convert(key, value)
        except ParameterError as err:
            raise ParameterError(f"{where}.{key}: {err}") from None


def resolved(where, scene, method, n, params):
    """params.resolve() of a run as `sphstudy run` will resolve it (the parameters together:
    t_out within t_end, integrator and density, ...); the ParameterError names ``where``."""
    try:
        resolve(scene, method, n, params)
    except ParameterError as err:
        raise ParameterError(f"{where}: {err}") from None


def _points(grid):
    keys = list(grid)
    values = [v if isinstance(v, list) else [v] for v in grid.values()]
    for combo in itertools.product(*values):
        yield dict(zip(keys, combo)), [k for k in keys if isinstance(grid[k], list)]


def _name(point, swept):
    parts = [point["scene"], point["method"], f"N{point['n']}"]
    parts += [f"{k}{point[k]:g}" if isinstance(point[k], (int, float)) else f"{k}_{point[k]}"
              for k in sorted(swept) if k not in ("scene", "method", "n")]
    if "variant" in point and "variant" not in swept:
        parts.append(point["variant"])
    return "_".join(str(p) for p in parts)


def campaign_runs(cfg, campaign):
    """{run name: (scene, method, n, parameter dict)} of one campaign, in config order.
    Raises ParameterError naming the offending key."""
    spec = cfg["campaigns"][campaign]
    base = dict(spec.get("base") or {})
    runs = {}
    for g, grid in enumerate(spec["grids"]):
        where = f"campaigns.{campaign}.grids[{g}]"
        for point, swept in _points({**base, **grid}):
            for key in ("scene", "method", "n"):
                if key not in point:
                    raise ParameterError(f"{where}: no {key}")
            if point["scene"] not in SCENES:
                raise ParameterError(f"{where}.scene: unknown scene {point['scene']!r}")
            if point["scene"] not in cfg["scenes"]:
                raise ParameterError(f"{where}.scene: no times for {point['scene']!r}: add "
                                     f"scenes.{point['scene']} (t_end, t_out)")
            if point["method"] not in METHODS:
                raise ParameterError(f"{where}.method: unknown method {point['method']!r}")
            try:
                side = particle_side(point["n"])
            except ParameterError as err:
                raise ParameterError(f"{where}.n: {err}") from None
            n = point["n"] = side * side        # an int, however the config wrote it
            params = study_params(cfg, point["scene"], point["method"])
            variant = point.get("variant")
            if variant is not None:
                if variant not in (cfg.get("variants") or {}):
                    raise ParameterError(f"{where}.variant: unknown variant {variant!r}")
                params.update(cfg["variants"][variant] or {})
                params["variant"] = variant
            own = {k: v for k, v in point.items() if k not in POINT_KEYS}
            checked(where, own)
            params.update(own)
            if "t_end" in point and "t_out" not in point:
                keep = [t for t in cfg["scenes"][point["scene"]]["t_out"]
                        if t <= point["t_end"]]
                params["t_out"] = times_arg(keep or [point["t_end"]])
            resolved(where + (f" (variants.{variant})" if variant else ""),
                     point["scene"], point["method"], n, params)
            name = _name(point, swept)
            if name in runs and runs[name][3] != params:
                raise ParameterError(f"{where}: a second, different run named {name}; "
                                     "give the key that differs as a list to name it")
            runs[name] = (point["scene"], point["method"], n, params)
    return runs


def run_file(cfg, campaign, name, run):
    """The file of a campaign run. A run identical to one of the main study's, or to one
    of an earlier campaign (config order), reuses that file instead of running again."""
    scene, method, n, params = run
    sweep = cfg["sweep"]
    if (scene in sweep["scenes"] and method in sweep["methods"] and n in sweep["n"]
            and _same(params, study_params(cfg, scene, method))):
        return f"{cfg['results']}/runs/{scene}/{method}_N{n}.nc"
    for other in cfg["campaigns"]:
        if other == campaign:
            break
        for other_name, (s, m, k, p) in campaign_runs(cfg, other).items():
            if (s, m, k) == (scene, method, n) and _same(p, params):
                return f"{cfg['results']}/{other}/{other_name}.nc"
    return f"{cfg['results']}/{campaign}/{name}.nc"


def _same(a, b):
    """Equal parameter sets, defaults filled in (variant label aside)."""
    def full(p):
        out = dict(DEFAULTS)
        out.update({k: convert(k, v) for k, v in p.items()})
        out.pop("variant")
        return out
    return full(a) == full(b)


def set_args(params):
    """The ``--set KEY=VALUE`` arguments of a parameter dict (sorted: stable job params)."""
    return " ".join(f"--set {k}={v}" for k, v in sorted(params.items()))


# Relative cost of a fluid particle-update by method (WCSPH's one-pass step: 1), rounded
# from results/benchmarks/throughput.csv and the schemes' step budgets
UPDATE_COST = {"wcsph": 1.0, "isph": 3.0, "isph_pps": 10.0, "iisph": 3.0}


def run_priority(scene, method, n, params):
    """A job's Snakemake priority: its estimated cost, in millions of WCSPH particle-updates
    (planned steps x particles x ``UPDATE_COST``), so that of the jobs ready the longest
    start first and no long one is left to run alone at the end. 0 for a run that cannot
    be planned (its job then reports why)."""
    from ..runner.simulate import plan
    try:
        p = plan(scene, method, int(n), **params)
    except (ParameterError, ValueError):
        return 0
    return int(p["n_steps"] * p["n_particles"] * UPDATE_COST.get(method, 2.0) / 1e6)
