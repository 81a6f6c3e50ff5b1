"""Command line: ``sphstudy run --scene couette --method wcsph --n 1600 --out FILE.nc``, and
``sphstudy reference --cells 256 --re 1000 --out FILE.nc`` (the finite-difference cavity), and
``sphstudy params`` (every parameter of ``--set``); ``sphstudy run ... --dry-run`` prints the
run's plan instead."""
import argparse
import os
import sys

from .params import ParameterError

# The scene's headline results, printed after a run when its summary has them
HEADLINE = ("max_error", "ghia_u_rms", "ghia_v_rms", "steady_indicator_final")


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        # one line, exit status 2, no usage dump
        print(f"sphstudy: error: {message}", file=sys.stderr)
        raise SystemExit(2)


def parser():
    p = _Parser(prog="sphstudy", description="SPH incompressibility study (Szewc 2010)")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    r = sub.add_parser("run", help="run one simulation and write its netCDF file")
    r.add_argument("--scene", default="couette", help="couette | cavity | poiseuille")
    r.add_argument("--method", default="wcsph", help="wcsph | isph")
    r.add_argument("--n", default="1600", help="fluid particles, a perfect square, 16 to 1e7 "
                   "(and at least 36 at h = 2 dx: the kernel reach must fit in the box)")
    r.add_argument("--out", help="output netCDF file (written atomically; its folder is "
                                 "created); required unless --dry-run")
    r.add_argument("--dry-run", dest="dry_run", action="store_true",
                   help="print the time step and step count the run would take, and stop")
    r.add_argument("--t-end", dest="t_end", help="end time (scene default)")
    r.add_argument("--dt", help="fixed time step (default: dt_mode)")
    r.add_argument("--threads", help="numba threads (default or 0: all cores)")
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="any parameter (sphstudy params lists them)")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument("--checkpoint-every", dest="checkpoint_every", type=float, metavar="SECONDS",
                   help="write a checkpoint (next to --out) every SECONDS of wall time")
    r.add_argument("--resume", action="store_true",
                   help="continue from the checkpoint of --out if there is one")
    f = sub.add_parser("reference", help="the finite-difference cavity reference (fdcavity.py)")
    f.add_argument("--cells", type=int, default=256, help="grid cells per side (default 256)")
    f.add_argument("--re", type=float, default=1000.0, help="Reynolds number (default 1000)")
    f.add_argument("--t-end", dest="t_end", type=float, default=55.0, help="end time (55)")
    f.add_argument("--out", required=True,
                   help="output netCDF file (written atomically; its folder is created)")
    sub.add_parser("params", help="list every parameter: default, allowed values, meaning")
    return p


def _shown(value):
    """A default as --set takes it: none, true / false, or the value."""
    if value is None:
        return "none"
    return str(value).lower() if isinstance(value, bool) else str(value)


def list_params():
    """``sphstudy params``: the parameter table of params.PARAMETERS."""
    import textwrap
    from .params import PARAMETERS, allowed
    text = "".join(f"{key}={_shown(default)}  ({allowed(key)})\n"
                   + textwrap.fill(meaning, 88, initial_indent="    ",
                                   subsequent_indent="    ") + "\n"
                   for key, (default, meaning) in PARAMETERS.items())
    try:
        sys.stdout.write(text)
        sys.stdout.flush()
    except BrokenPipeError:        # `sphstudy params | head`: the reader has seen enough
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    return 0


def _fail(message, status=2):
    print(f"sphstudy: error: {message}", file=sys.stderr)
    return status


def _check_out(path):
    """0, or --out's reason as one line and exit status 2: checked before any work."""
    from .io import check_writable
    if not str(path).endswith(".nc"):
        return _fail(f"--out must name a netCDF file, FILE.nc; got {path!r}")
    try:
        check_writable(path)
    except OSError as err:
        return _fail(f"--out: {err}")
    return 0


def _write(ds, path):
    """write_netcdf, with a failure (disk full, folder gone) as one line: exit status 1."""
    from .io import write_netcdf
    try:
        write_netcdf(ds, path)
    except OSError as err:
        return _fail(f"--out: cannot write {path}: {err.strerror or err}", 1)
    return 0


def reference(args):
    """``sphstudy reference``: the transient finite-difference cavity to one file."""
    from ..flows.fdcavity import solve
    if status := _check_out(args.out):
        return status
    try:
        ds = solve(args.cells, args.re, args.t_end)
    except ValueError as err:
        return _fail(err)
    if status := _write(ds, args.out):
        return status
    print(f"{args.out}: {args.cells}^2 cells, Re = {args.re:g}, t = {args.t_end:g}, "
          f"steady indicator {ds.attrs['steady_indicator_final']:.2e}")
    return 0


def dry_run(args, params):
    """``sphstudy run --dry-run``: the run's plan (``run.plan``) in one line; nothing run or
    written."""
    from .simulate import plan
    try:
        p = plan(args.scene, args.method, args.n, **params)
    except (ParameterError, ValueError) as err:
        return _fail(err)
    extra = f", {p['integrator']}, c = {p['c']:g}" if p["method"] == "wcsph" else ""
    print(f"{p['scene']} {p['method']} N = {p['n_particles']}: dt {p['dt']:.4g}, "
          f"{p['n_steps']} steps to t = {p['t_end']:g}{extra}, h = {p['h']:.4g}, "
          f"nu = {p['nu']:g}; nothing run or written")
    return 0


def main(argv=None):
    args = parser().parse_args(argv)
    if args.command == "reference":
        return reference(args)
    if args.command == "params":
        return list_params()
    params = {}
    for item in args.set:
        key, sep, value = item.partition("=")
        if not sep or not key:
            return _fail(f"--set expects KEY=VALUE, got {item!r}")
        params[key.strip()] = value.strip()
    for key in ("t_end", "dt", "threads"):
        if getattr(args, key) is not None:
            params[key] = getattr(args, key)
    if args.checkpoint_every is not None and not args.checkpoint_every > 0:
        return _fail("--checkpoint-every must be > 0")
    if args.dry_run:
        return dry_run(args, params)
    if args.out is None:
        return _fail("--out is required (or --dry-run)")
    from . import checkpoint
    from .params import resolve
    from .simulate import Interrupted, run
    ckpt = checkpoint.path_for(args.out)
    use_ckpt = args.resume or args.checkpoint_every is not None
    if use_ckpt and not args.resume and os.path.exists(ckpt):
        os.remove(ckpt)                                   # a fresh start was asked for
    try:
        resolve(args.scene, args.method, args.n, params)   # fail fast, before any work
        if status := _check_out(args.out):
            return status
        ds = run(args.scene, args.method, args.n, progress=not args.quiet,
                 checkpoint=ckpt if use_ckpt else None,
                 checkpoint_every=args.checkpoint_every, **params)
    except (ParameterError, ValueError) as err:
        return _fail(err)
    except MemoryError:
        return _fail(f"not enough memory for this run (--n {args.n})", 1)
    except Interrupted as err:
        print(f"sphstudy: {err}; rerun with --resume to continue", file=sys.stderr)
        return 130
    except KeyboardInterrupt:
        print("sphstudy: interrupted; no output written", file=sys.stderr)
        return 130
    if status := _write(ds, args.out):
        return status                                 # the checkpoint, if any, is kept
    if use_ckpt and os.path.exists(ckpt):
        os.remove(ckpt)
    found = [f"{key} {ds.attrs[key]:.3g}" for key in HEADLINE if key in ds.attrs]
    print(f"{args.out}: {ds.attrs['status']}, {ds.attrs['n_steps']} steps, "
          f"{ds.attrs['wall_time_s']:.1f} s" + "".join(f"; {item}" for item in found))
    return 0

