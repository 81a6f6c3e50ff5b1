"""Property-based tests (hypothesis): conservation, kernel sums, and clean errors for random
bad input (CLI and config)."""
import contextlib
import io
import math
from pathlib import Path

import jsonschema
import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sphstudy.runner import cli
from sphstudy.core.ghosts import Domain
from sphstudy.study.config import error as config_error
from sphstudy.core.kernel import w
from sphstudy.core.cells import LANES, SUB
from sphstudy.core.lists import rebuild

from reference_sums import fast_rates, rates

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = ROOT / "workflow" / "schemas" / "config.schema.yaml"
BASE = yaml.safe_load((ROOT / "config.yaml").read_text())
SCHEMA_DOC = yaml.safe_load(SCHEMA.read_text())
SCHEMA_VALIDATOR = jsonschema.validators.validator_for(SCHEMA_DOC)(SCHEMA_DOC)
FAST = settings(max_examples=120, deadline=None,
                suppress_health_check=[HealthCheck.too_slow])


@FAST
@given(st.integers(20, 120), st.integers(0, 2**31 - 1), st.floats(0.05, 0.2))
def test_pair_forces_conserve_linear_momentum_in_periodic_box(n, seed, h):
    rng = np.random.default_rng(seed)
    pos = rng.random((n, 2))
    vel = rng.normal(size=(n, 2))
    rho = 1 + 0.05 * rng.random(n)
    p = rng.normal(size=n)
    m = np.full(n, 1.0 / n)
    lo, hi = np.zeros(2), np.ones(2)
    nb = rebuild(pos, vel, rho, p, m, n, Domain(lo, hi, np.array([True, True]),
                                                np.zeros(4, bool), np.zeros((4, 2)), 0),
                 2.1 * h, True)
    for form in (0, 1):
        _, pres, visc = fast_rates(nb, n, h, 0.1, 0.01 * h * h, form, None, 1.0 / n)
        acc = pres + visc
        total = (m[:, None] * acc).sum(axis=0)
        scale = (m[:, None] * np.abs(acc)).sum() + 1e-300
        assert np.all(np.abs(total) <= 1e-10 * scale)


@FAST
@given(st.integers(30, 150), st.integers(0, 2**31 - 1), st.sampled_from([0, 1]),
       st.booleans(), st.booleans(), st.booleans())
def test_pair_loop_equals_plain_formulas(n, seed, form, walls, unit, of_pressure):
    """The solver's pair loop (each pair once, in runs of cell-sorted slots, both partners
    updated, a ghost's own sums dropped) gives the sums of the plain formulas (numpy gather
    over full lists) for every term, ghosts included, with per-particle masses and with the
    unit-mass path, the diffusion term of the density (delta-SPH) and of the pressure
    (EDAC)."""
    rng = np.random.default_rng(seed)
    pos = 0.02 + 0.96 * rng.random((n, 2))
    vel = rng.normal(size=(n, 2))
    rho = 1 + 0.05 * rng.random(n)
    p = rng.normal(size=n)
    m = np.full(n, 1.0 / n) if unit else rng.uniform(0.5, 1.5, n) / n
    h = 0.1
    wall_on = np.array([walls] * 4)
    domain = Domain(np.zeros(2), np.ones(2), np.array([not walls, not walls]), wall_on,
                    np.array([[0, 0], [0, 0], [0, 0], [1.0, 0]]), 0)
    nb = rebuild(pos, vel, rho, p, m, n, domain, 2.1 * h, True)
    fast = fast_rates(nb, n, h, 0.1, 0.01 * h * h, form, 0.3, m[0] if unit else None,
                      of_pressure)
    ref = rates(nb, n, h, 0.1, 0.01 * h * h, form == 0, 0.3, of_pressure)
    for name, a, b in zip(("continuity", "pressure", "viscous"), fast, ref):
        assert np.allclose(a, b, rtol=1e-10, atol=1e-10 * np.abs(b).max()), name


@FAST
@given(st.floats(1.3, 3.0), st.floats(0, 1), st.floats(0, 1))
def test_random_lattice_kernel_sum(h_factor, sx, sy):
    """sum_b W dx^2 = 1 (2.4) on any shifted lattice, to an error that falls at least as
    (dx/h)^5 (measured: 1.0e-2 at h = 1.3 dx, 1.3e-3 at 2 dx, 4e-4 at 2.5 dx)."""
    k = np.arange(-8, 9, dtype=float)
    x, y = (a.ravel() for a in np.meshgrid(k + sx, k + sy))
    total = sum(w(math.hypot(a, b), h_factor) for a, b in zip(x, y))
    assert abs(total - 1.0) < 0.015 * (1.3 / h_factor) ** 5


TOKENS = st.sampled_from(["--scene", "--method", "--n", "--dt", "--t-end", "--threads",
                          "--set", "--out", "--checkpoint-every", "--bogus", "run", "x",
                          "-1", "0", "1e-3", "nan", "inf", "16", "17", "400", "cavity",
                          "wcsph", "h_factor=abc", "c_factor=-2", "viscous=foo", "dt=0",
                          "n_samples=1.5", "bad_key=1", "threads=-1", "=", ""])


@settings(max_examples=150, deadline=None)
@given(st.lists(TOKENS, max_size=8))
def test_random_cli_arguments_fail_cleanly(tmp_path_factory, args):
    out = tmp_path_factory.mktemp("cli") / "never.nc"
    argv = ["run", *args, "--t-end", "-1", "--out", str(out)]   # never runs a simulation
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = cli.main(argv)
        except SystemExit as exc:
            code = exc.code
    assert code == 2
    text = err.getvalue()
    assert "Traceback" not in text and len(text.strip().splitlines()) == 1
    assert not out.exists()


VALUES = st.one_of(st.none(), st.booleans(), st.integers(-5, 5000), st.floats(-1e3, 1e3),
                   st.text(max_size=5), st.lists(st.integers(-2, 3000), max_size=3),
                   st.dictionaries(st.text(max_size=4), st.integers(), max_size=2))
PATHS = st.sampled_from([("sweep", "n"), ("sweep", "scenes"), ("sweep", "methods"),
                         ("dt_mode",), ("dt",), ("threads",), ("poisson_solver",),
                         ("scenes", "cavity", "t_end"), ("scenes", "couette", "t_out"),
                         ("params", "wcsph"), ("params", "isph", "h_factor"),
                         ("resources", "mem_mb"), ("results",), ("typo_key",)])


@pytest.mark.slow
@settings(max_examples=150, deadline=None)
@given(PATHS, VALUES)
def test_random_config_values_give_one_line_or_pass(path, value):
    assert SCHEMA_VALIDATOR.is_valid(BASE)
    cfg = yaml.safe_load(yaml.safe_dump(BASE))
    node = cfg
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    msg = config_error(cfg, SCHEMA)     # never raises: a message or None
    if msg is not None:
        assert "\n" not in msg and len(msg) < 400
    # BASE is valid, so a config the schema itself rejects (checked here independently of
    # sphstudy.config) was made so by the perturbed key: a message, and it names that key
    if not SCHEMA_VALIDATOR.is_valid(cfg):
        assert msg is not None, (path, value)
        assert path[0] in msg, (path, value, msg)


@FAST
@given(st.integers(20, 200), st.integers(0, 2**31 - 1), st.booleans(), st.floats(0.12, 0.3))
def test_runs_hold_every_pair_within_rc_once(n, seed, walls, rc):
    """The pair loop's runs (``cells.cell_runs``, fluid and ghosts together) hold every pair
    closer than rc with a fluid member exactly once, each run a multiple of LANES long, and
    every other slot they take in is farther than rc, empty, or a ghost with a ghost (whose
    sums are dropped), at most once: the loop adds each fluid pair's terms once."""
    rng = np.random.default_rng(seed)
    pos = rng.random((n, 2))
    domain = Domain(np.zeros(2), np.ones(2), np.array([not walls, not walls]),
                    np.array([walls] * 4), np.zeros((4, 2)), 0)
    lists = rebuild(pos, np.zeros((n, 2)), np.ones(n), np.zeros(n), np.full(n, 1.0 / n), n,
                    domain, rc, False)
    everyone, runs = lists.all.pos, lists.runs
    seen = {}
    for s in range(len(runs.order)):
        for first, last, _ in runs.runs[s]:
            assert (last - first) % LANES == 0
            for t in range(first, last):
                a, b = runs.order[s], runs.order[t]
                assert a >= 0 and t > s
                if b >= 0 and np.sum((everyone[a] - everyone[b]) ** 2) < rc * rc:
                    key = (min(a, b), max(a, b))
                    seen[key] = seen.get(key, 0) + 1
    d2 = np.sum((everyone[:, None] - everyone[None]) ** 2, axis=2)
    a, b = np.nonzero(np.triu(d2 < rc * rc, 1))
    fluid_pairs = {(i, j) for i, j in zip(a.tolist(), b.tolist()) if i < n}
    assert {key for key in seen if key[0] < n} == fluid_pairs
    assert set(seen.values()) == {1}
    assert np.array_equal(np.sort(runs.order[runs.order >= 0]), np.arange(len(everyone)))
    assert np.array_equal(runs.order[runs.slot], np.arange(len(everyone)))


@FAST
@given(st.integers(20, 200), st.integers(0, 2**31 - 1), st.booleans(), st.floats(0.12, 0.3))
def test_shells_hold_every_partner_within_rc_once(n, seed, walls, rc):
    """The full shells of the gather loop (``cells.cell_runs`` with ``shell``) hold, for
    each fluid particle, every particle closer than rc (fluid or ghost, itself included)
    exactly once, each run a multiple of LANES long; the other slots they take in are
    farther than rc or empty. Without ``shell`` there are none."""
    rng = np.random.default_rng(seed)
    pos = rng.random((n, 2))
    domain = Domain(np.zeros(2), np.ones(2), np.array([not walls, not walls]),
                    np.array([walls] * 4), np.zeros((4, 2)), 0)
    args = (pos, np.zeros((n, 2)), np.ones(n), np.zeros(n), np.full(n, 1.0 / n), n, domain, rc,
            False)
    assert rebuild(*args).runs.shell.shape[0] == 0
    lists = rebuild(*args, True)
    everyone, runs = lists.all.pos, lists.runs
    assert runs.shell.shape == (n, 2 * SUB + 1, 2)
    d2 = np.sum((everyone[:n, None] - everyone[None]) ** 2, axis=2)
    for i in range(n):
        found = []
        for first, last in runs.shell[i]:
            assert (last - first) % LANES == 0 and first <= last
            for t in range(first, last):
                b = runs.order[t]
                if b >= 0 and d2[i, b] < rc * rc:
                    found.append(b)
        assert sorted(found) == np.nonzero(d2[i] < rc * rc)[0].tolist(), i
