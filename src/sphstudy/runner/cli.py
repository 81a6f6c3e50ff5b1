"""Command line: ``sphstudy run --scene couette --method wcsph --n 1600 --out FILE.nc``, and
``sphstudy reference --cells 256 --re 1000 --out FILE.nc`` (the finite-difference cavity), and
``sphstudy params`` (every parameter of ``--set``); ``sphstudy run ... --dry-run`` prints the
run's plan instead.

Exit status (``EXIT``): 0 the run completed (or stopped at steady state) and its file is
written; 1 the run or its write failed (memory, disk: the line says where the result is
kept, if anywhere); 2 refused before any work (bad input, an --out that exists or that
another run is writing); 3 the run diverged (its file is written, its status says when and
why: a shell or a script must not take it for a result); 130 stopped by SIGINT or SIGTERM.
Every failure is one line on stderr, never a traceback.
"""
import argparse
import math
import os
import signal
import sys

# The scene's headline results, printed after a run when its summary has them
HEADLINE = ("max_error", "ghia_u_rms", "ghia_v_rms", "steady_indicator_final", "tg_l1_u",
            "tg_l1_p", "tg_decay_rate_error")
EXIT = {"completed": 0, "failed": 1, "refused": 2, "diverged": 3, "interrupted": 130}


def _one_line(message):
    """A message as one line (a value with a newline in it must not make two)."""
    return " ".join(str(message).splitlines())


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        # one line, exit status 2, no usage dump
        print(f"sphstudy: error: {_one_line(message)}", file=sys.stderr)
        raise SystemExit(EXIT["refused"])


class _Version(argparse.Action):
    """--version: the version and the source digest (which code this is, finer than the
    version: every output file records both), computed only when asked for."""

    def __init__(self, option_strings, dest, **kw):
        super().__init__(option_strings, dest, nargs=0, help="print the version and exit")

    def __call__(self, parser, namespace, values, option_string=None):
        from ..provenance import __version__, source_digest
        print(f"sphstudy {__version__} (source {source_digest()})")
        parser.exit()


def parser():
    p = _Parser(prog="sphstudy", description="SPH incompressibility study (Szewc 2010)",
                epilog="exit status: 0 completed, 1 failed (memory, disk), 2 refused before "
                       "any work, 3 diverged (file written), 130 interrupted")
    p.add_argument("--version", action=_Version)
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    r = sub.add_parser("run", help="run one simulation and write its netCDF file")
    r.add_argument("--scene", default="couette", help="couette | cavity | poiseuille | "
                   "taylor_green")
    r.add_argument("--method", default="wcsph", help="wcsph | isph | edac | tvf | "
                   "isph_pps | iisph")
    r.add_argument("--n", default="1600", help="fluid particles, a perfect square, 16 to 1e7 "
                   "(and at least 36 at h = 2 dx: the kernel reach must fit in the box)")
    r.add_argument("--out", help="output netCDF file (written atomically; its folder is "
                                 "created); required unless --dry-run")
    r.add_argument("--force", action="store_true",
                   help="replace --out if it exists (else an existing file is refused)")
    r.add_argument("--dry-run", dest="dry_run", action="store_true",
                   help="print the time step and step count the run would take, and stop")
    r.add_argument("--t-end", dest="t_end", help="end time (scene default)")
    r.add_argument("--dt", help="fixed time step (default: dt_mode)")
    r.add_argument("--threads", help="numba threads (default 1; 0: all cores); results are "
                                     "bitwise the same on any number")
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="any parameter (sphstudy params lists them)")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument("--checkpoint-every", dest="checkpoint_every", type=float, metavar="SECONDS",
                   help="write a checkpoint (next to --out) every SECONDS of wall time")
    r.add_argument("--resume", action="store_true",
                   help="continue from the checkpoint of --out if there is one (else run "
                        "afresh, replacing --out if it exists)")
    f = sub.add_parser("reference", help="the finite-difference cavity reference (fdcavity.py)")
    f.add_argument("--cells", type=int, default=256, help="grid cells per side (default 256)")
    f.add_argument("--re", type=float, default=1000.0, help="Reynolds number (default 1000)")
    f.add_argument("--t-end", dest="t_end", type=float, default=55.0, help="end time (55)")
    f.add_argument("--out", required=True,
                   help="output netCDF file (written atomically; its folder is created)")
    f.add_argument("--force", action="store_true",
                   help="replace --out if it exists (else an existing file is refused)")
    v = sub.add_parser("view", help="plot a run file: the particles coloured by a field, the "
                                    "profiles against their references, the time series")
    v.add_argument("file", metavar="RUN.nc", help="a file of sphstudy run or reference")
    v.add_argument("--field", default="speed", help="particle colour: speed (default), u, v, "
                                                   "p or rho")
    v.add_argument("--time", type=float, help="show the snapshot at the output time nearest "
                   "this (a file run with snapshots=true; default: the final state)")
    v.add_argument("--out", help="write the figure to this PNG (or PDF, SVG) file instead of "
                                 "showing it on the screen")
    e = sub.add_parser("export", help="the particles of a run file as VTK files for ParaView "
                                      "(needs meshio: pip install 'sphstudy[vtk]')")
    e.add_argument("file", metavar="RUN.nc", help="a file of sphstudy run")
    e.add_argument("--vtk", required=True, metavar="DIR", help="folder for <stem>.pvd (the "
                   "time series ParaView opens) and <stem>_<k>.vtu (one per state)")
    sub.add_parser("params", help="list every parameter: default, allowed values, meaning "
                                  "(one marked 'wcsph only' or 'isph only' is refused, set, "
                                  "by the other method: it would do nothing there)")
    return p


def _shown(value):
    """A default as --set takes it: none, true / false, or the value."""
    if value is None:
        return "none"
    return str(value).lower() if isinstance(value, bool) else str(value)


def list_params():
    """``sphstudy params``: the parameter table of params.PARAMETERS, each parameter that
    one method only reads marked so (the other method refuses it)."""
    import textwrap
    from .params import PARAMETERS, allowed, applies
    text = "".join(f"{key}={_shown(default)}  ({allowed(key)}{applies(key)})\n"
                   + textwrap.fill(meaning, 88, initial_indent="    ",
                                   subsequent_indent="    ") + "\n"
                   for key, (default, meaning) in PARAMETERS.items())
    try:
        sys.stdout.write(text)
        sys.stdout.flush()
    except BrokenPipeError:        # `sphstudy params | head`: the reader has seen enough
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    return 0


def _fail(message, status=EXIT["refused"]):
    print(f"sphstudy: error: {_one_line(message)}", file=sys.stderr)
    return status


def _warn(message):
    print(f"sphstudy: warning: {_one_line(message)}", file=sys.stderr)


def _check_out(path, replace, how="--force replaces it"):
    """0, or --out's reason as one line and exit status 2: checked before any work. An
    existing file is refused unless ``replace`` (the line says ``how`` it would be)."""
    from .io import check_writable
    if not str(path).endswith(".nc"):
        return _fail(f"--out must name a netCDF file, FILE.nc; got {path!r}")
    try:
        check_writable(path)
    except OSError as err:
        return _fail(f"--out: {err}")
    if os.path.exists(path) and not replace:
        return _fail(f"--out {path} exists: {how}")
    return 0


def _write(ds, path, kept=None):
    """write_netcdf, and a failure of any kind (a full disk comes out of netCDF as
    RuntimeError "NetCDF: HDF error", not OSError) as one line, exit status 1. The result
    is not lost: it is written instead beside ``path`` or, failing that, in the temporary
    folder (``io.write_kept``), and the line says where; ``kept`` (a checkpoint) is named
    too."""
    from .io import write_kept, write_netcdf
    try:
        write_netcdf(ds, path)
    except Exception as err:      # whatever it is, keep the result
        why = getattr(err, "strerror", None) or err
        saved = write_kept(ds, path)
        where = f"the result is kept in {saved}" if saved else "the result could not be kept"
        if kept is not None and os.path.exists(kept):
            where += f" (and the checkpoint {kept}: --resume continues from it)"
        return _fail(f"--out: cannot write {path} ({type(err).__name__}: {why}); {where}",
                     EXIT["failed"])
    return 0


def reference(args):
    """``sphstudy reference``: the transient finite-difference cavity to one file."""
    from ..flows.fdcavity import check_run, solve
    try:
        check_run(args.cells, args.re, args.t_end)      # before any work
    except ValueError as err:
        return _fail(err)
    if status := _check_out(args.out, args.force):
        return status
    ds = solve(args.cells, args.re, args.t_end)
    if status := _write(ds, args.out):
        return status
    print(f"{args.out}: {args.cells}^2 cells, Re = {args.re:g}, t = {args.t_end:g}, "
          f"steady indicator {ds.attrs['steady_indicator_final']:.2e}")
    return 0


def dry_run(args, params):
    """``sphstudy run --dry-run``: the run's plan (``run.plan``) in one line; nothing run,
    written or allocated (``loop.Scales``)."""
    from .simulate import plan
    try:
        p = plan(args.scene, args.method, args.n, **params)
    except ValueError as err:                    # ParameterError among them
        return _fail(err)
    extra = f", {p['integrator']}, c = {p['c']:g}" if p["method"] == "wcsph" else ""
    print(f"{p['scene']} {p['method']} N = {p['n_particles']}: dt {p['dt']:.4g}, "
          f"{p['n_steps']} steps to t = {p['t_end']:g}{extra}, h = {p['h']:.4g}, "
          f"nu = {p['nu']:g}; nothing run or written")
    return 0


def _open_run(path):
    """The Dataset of a run or reference file, or one line saying why it cannot be read."""
    import xarray as xr
    if not os.path.isfile(path):
        raise ValueError(f"{path}: no such file")
    try:
        ds = xr.open_dataset(path).load()
    except Exception as err:            # not netCDF, truncated: whatever the engine says
        raise ValueError(f"{path} is not a readable netCDF file ({type(err).__name__})") \
            from None
    if "t_sample" not in ds:
        raise ValueError(f"{path} is not a file of sphstudy run or reference (no t_sample; "
                         "a file of an older sphstudy is rerun to be read)")
    return ds


def view(args):
    """``sphstudy view``: the figure of a run file (``tools.view``) on the screen or to a
    file."""
    from ..tools.view import FIELDS
    if args.field not in FIELDS:
        return _fail(f"--field must be one of {', '.join(FIELDS)}, got {args.field!r}")
    if args.time is not None and not math.isfinite(args.time):
        return _fail(f"--time must be a finite number, got {args.time}")
    screen = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY") \
        or sys.platform in ("darwin", "win32")
    if args.out is None and not screen:
        return _fail("no screen to show the figure on: give --out FILE.png")
    if args.out is not None:
        ext = os.path.splitext(args.out)[1].lower()
        if ext not in (".png", ".pdf", ".svg"):
            return _fail(f"--out must end in .png, .pdf or .svg, got {args.out!r}")
        from .io import check_writable
        try:
            check_writable(args.out)
        except OSError as err:
            return _fail(f"--out: {err}")
    try:
        ds = _open_run(args.file)
    except ValueError as err:
        return _fail(err)
    import matplotlib
    if args.out is not None:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from ..tools.view import figure
    fig = figure(ds, args.field, args.time)
    if args.out is None:
        plt.show()
        return 0
    from .io import atomic
    with atomic(args.out) as tmp:
        fig.savefig(tmp, dpi=120, format=os.path.splitext(args.out)[1][1:])
    print(f"{args.out}: {args.file}")
    return 0


def export(args):
    """``sphstudy export --vtk``: the particles of a run file as VTK files (``tools.export``)."""
    try:
        import meshio  # noqa: F401  (checked before any work)
    except ImportError:
        return _fail("export needs meshio: pip install 'sphstudy[vtk]' (or pip install meshio)")
    from ..tools.export import vtk
    from ..tools.states import NoParticles
    if os.path.exists(args.vtk) and not os.path.isdir(args.vtk):
        return _fail(f"--vtk {args.vtk} is a file, not a folder")
    try:
        ds = _open_run(args.file)
        stem = os.path.splitext(os.path.basename(args.file))[0]
        paths = vtk(ds, args.vtk, stem)
    except NoParticles as err:
        return _fail(f"{args.file}: {err}")
    except ValueError as err:
        return _fail(err)
    except OSError as err:
        return _fail(f"--vtk: cannot write in {args.vtk} ({err.strerror or err})",
                     EXIT["failed"])
    print(f"{paths[0]}: {len(paths) - 1} particle file(s) of {ds.attrs['n_particles']} "
          "particles; ParaView opens the .pvd")
    return 0


def _terminate(signum, frame):
    raise KeyboardInterrupt(f"signal {signum}")


def main(argv=None):
    """The command line; its exit status (``EXIT``). SIGINT and SIGTERM stop it with one
    line and status 130 wherever they land (``simulate._Signals`` inside a run)."""
    old = None
    try:
        if _main_thread():
            old = signal.signal(signal.SIGTERM, _terminate)    # as Ctrl-C: one line, 130
        status = _main(argv)
        if argv is None and status == EXIT["interrupted"]:
            _exit_now(status)
        return status
    except KeyboardInterrupt:
        print("sphstudy: interrupted; no output written", file=sys.stderr)
        if argv is None:
            _exit_now(EXIT["interrupted"])
        return EXIT["interrupted"]
    finally:
        if argv is None and old is not None:
            # the program (sys.exit(main())): its work is done and its status decided; a
            # signal now, during the interpreter's exit, would only be a traceback or a
            # death by signal hiding that status
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            signal.signal(signal.SIGTERM, signal.SIG_IGN)
        elif old is not None:
            signal.signal(signal.SIGTERM, old)


def _exit_now(status):
    """End the program at once with ``status`` (its streams flushed): after an interrupt the
    interpreter's own exit could still die by SIGINT (exit -2, measured in 2 of 20 random
    interrupts) instead of reporting 130. Nothing is left to clean up: no output was
    written, the lock is released and the checkpoint, if any, is whole."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(status)


def _main_thread():
    import threading
    return threading.current_thread() is threading.main_thread()


def _main(argv):
    args = parser().parse_args(argv)
    if args.command == "reference":
        return reference(args)
    if args.command == "params":
        return list_params()
    if args.command in ("view", "export"):
        return (view if args.command == "view" else export)(args)
    params = {}
    for item in args.set:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            return _fail(f"--set expects KEY=VALUE, got {item!r}")
        params[key.strip()] = value.strip()
    for key in ("t_end", "dt", "threads"):
        if getattr(args, key) is not None:
            option = "--" + key.replace("_", "-")
            if key in params:          # which one was meant? neither silently wins
                return _fail(f"{option} {getattr(args, key)} and --set {key}={params[key]} "
                             "both given: give one")
            params[key] = getattr(args, key)
    if args.checkpoint_every is not None and not args.checkpoint_every > 0:
        return _fail("--checkpoint-every must be > 0")
    if args.dry_run:
        return dry_run(args, params)
    if args.out is None:
        return _fail("--out is required (or --dry-run)")
    from .params import resolve
    try:
        resolve(args.scene, args.method, args.n, params)   # fail fast, before any work
    except ValueError as err:
        return _fail(err)
    if status := _check_out(args.out, args.force or args.resume, "--force replaces it "
                            "(--resume continues its run from a checkpoint, or redoes it)"):
        return status
    from . import checkpoint
    from .io import Busy, check_writable, lock
    ckpt = checkpoint.path_for(args.out)
    use_ckpt = args.resume or args.checkpoint_every is not None
    if use_ckpt:
        try:
            check_writable(ckpt)              # a folder there: refused now, not at the end
        except OSError as err:
            return _fail(f"checkpoint of --out: {err}")
    try:
        with lock(args.out):
            return _run(args, params, ckpt, use_ckpt)
    except Busy as err:
        return _fail(err)


def _run(args, params, ckpt, use_ckpt):
    """The run of ``sphstudy run``, its output's lock held."""
    from .simulate import Interrupted, run
    if os.path.exists(ckpt) and not args.resume:
        if use_ckpt:
            _warn(f"starting afresh: the checkpoint of an earlier, unfinished run of "
                  f"{args.out} is replaced (--resume would continue it)")
            os.remove(ckpt)
        else:
            _warn(f"a checkpoint of an earlier, unfinished run of {args.out} is left as it "
                  "is (--resume would continue it)")
    try:
        ds = run(args.scene, args.method, args.n, progress=not args.quiet,
                 checkpoint=ckpt if use_ckpt else None,
                 checkpoint_every=args.checkpoint_every, **params)
    except ValueError as err:
        return _fail(err)
    except MemoryError:
        return _fail(f"not enough memory for this run (--n {args.n})", EXIT["failed"])
    except Interrupted as err:
        print(f"sphstudy: {err}; rerun with --resume to continue", file=sys.stderr)
        return EXIT["interrupted"]
    if status := _write(ds, args.out, ckpt if use_ckpt else None):
        return status                                 # the checkpoint, if any, is kept
    if use_ckpt and os.path.exists(ckpt):
        os.remove(ckpt)
    found = [f"{key} {ds.attrs[key]:.3g}" for key in HEADLINE if key in ds.attrs]
    print(f"{args.out}: {ds.attrs['status']}, {ds.attrs['n_steps']} steps, "
          f"{ds.attrs['wall_time_s']:.1f} s" + "".join(f"; {item}" for item in found))
    if str(ds.attrs["status"]).startswith("diverged"):
        print(f"sphstudy: DIVERGED: {args.out} is written, but the run {ds.attrs['status']} "
              f"(exit status {EXIT['diverged']})", file=sys.stderr)
        return EXIT["diverged"]
    return 0
