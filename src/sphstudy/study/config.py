"""Validation of the study configuration (config.yaml) for the Snakefile: the JSON schema
(workflow/schemas/config.schema.yaml, through snakemake.utils.validate) and what a schema
cannot say. Every failure is one line naming the key."""

import itertools

import jsonschema
import yaml

from ..runner.params import ParameterError, particle_side

TOP_LEVEL_ONLY = ("t_end", "t_out", "dt", "dt_mode", "threads", "poisson_solver")


def schema_error(cfg, schema_path):
    """The most relevant schema violation as 'key.path: message', or None."""
    with open(schema_path) as fh:
        schema = yaml.safe_load(fh)
    err = jsonschema.exceptions.best_match(
        jsonschema.Draft202012Validator(schema).iter_errors(cfg))
    if err is None:
        return None
    where = ".".join(str(p) for p in err.absolute_path) or "(top level)"
    return f"{where}: {err.message}"


def semantic_error(cfg):
    """Checks beyond the schema (cfg already schema-valid), as one line, or None: each key,
    then every run of the study and of the campaigns resolved as `sphstudy run` resolves it."""
    try:
        _check(cfg)
    except ParameterError as err:
        return str(err)
    return None


def yaml_error(path):
    """The YAML syntax error of the file at ``path`` as one line with its line and column,
    or None (Snakemake's own message for it gives neither). A missing file is None: the
    Snakefile's configfile directive says so."""
    try:
        with open(path) as fh:
            yaml.safe_load(fh)
    except OSError:
        return None
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        where = f", line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        what = " ".join(x for x in (err.context, err.problem) if x)
        return f"{path}{where}: {what or 'not valid YAML'}"
    except yaml.YAMLError as err:
        return f"{path}: " + " ".join(str(err).split())
    return None


def _whole(where, value):
    """A count written as an integer: 400.0 passes the schema (JSON Schema's integer is any
    number without a fraction) but would name the file wcsph_N400.0.nc, which no rule
    makes."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise ParameterError(f"{where}: write {value!r} as an integer (it names files and "
                             "command-line arguments)")


def _check(cfg):
    from .campaigns import campaign_runs, checked, resolved, study_params
    for n in cfg["sweep"]["n"]:
        _whole("sweep.n", n)
        try:
            particle_side(n)
        except ParameterError as err:
            raise ParameterError(f"sweep.n: {err}") from None
    if "reference" in cfg:
        from ..flows.fdcavity import check_cells
        _whole("reference.cells", cfg["reference"]["cells"])
        try:
            check_cells(cfg["reference"]["cells"])
        except ValueError as err:
            raise ParameterError(f"reference.cells: {err}") from None
    for scene in cfg["sweep"]["scenes"]:
        if scene not in cfg["scenes"]:
            raise ParameterError(f"scenes.{scene}: missing (t_end, t_out)")
    for scene, times in cfg["scenes"].items():
        late = [t for t in times["t_out"] if t > times["t_end"]]
        if late:
            raise ParameterError(f"scenes.{scene}.t_out: {late} beyond t_end = "
                                 f"{times['t_end']}")
    for group, values in cfg["params"].items():
        for key in values or {}:
            if key in TOP_LEVEL_ONLY:
                raise ParameterError(f"params.{group}.{key}: set it at the top level")
        checked(f"params.{group}", values or {})
    for name, values in (cfg.get("variants") or {}).items():
        checked(f"variants.{name}", values or {})
    sweep = cfg["sweep"]
    for scene, method in itertools.product(sweep["scenes"], sweep["methods"]):
        where = " + ".join(f"params.{g}" for g in ("all", method) if cfg["params"].get(g))
        for n in sweep["n"]:
            resolved(f"{where or 'sweep'} (the {scene} {method} N = {n} run)", scene, method,
                     n, study_params(cfg, scene, method))
    for campaign in cfg.get("campaigns") or {}:
        campaign_runs(cfg, campaign)


def error(cfg, schema_path):
    """The first problem with cfg, or None."""
    return schema_error(cfg, schema_path) or semantic_error(cfg)
