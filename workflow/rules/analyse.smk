rule summary:
    input:
        runs=run_files(),
        reference=reference_files(),
    output:
        summary=report(f"{RESULTS}/summary.csv", category="tables",
                       caption="../report/summary.rst"),
        series=report(f"{RESULTS}/series.csv", category="tables",
                      caption="../report/series.rst"),
    log:
        f"{RESULTS}/logs/summary.log",
    script:
        "../scripts/summary.py"


rule lattice:
    """The linear analyses of the lattice pair sums (core/lattice.py) at each h/dx."""
    output:
        report(f"{RESULTS}/lattice.csv", category="tables", caption="../report/lattice.rst"),
    log:
        f"{RESULTS}/logs/lattice.log",
    script:
        "../scripts/lattice.py"
