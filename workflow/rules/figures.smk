FIGURES = ["fig04_couette_profiles", "fig05_couette_density", "fig06_couette_cpu_time",
           "fig08_cavity_wcsph_ghia", "fig09_cavity_isph_ghia", "fig10_cavity_density",
           "fig11_cavity_cpu_time", "cavity_flow", "cavity_steady"]


rule figures:
    input:
        runs=run_files(),
        reference=reference_files(),
    output:
        [report(f"{RESULTS}/figures/{name}.png", category="paper figures") for name in FIGURES],
    log:
        f"{RESULTS}/logs/figures.log",
    benchmark:
        f"{RESULTS}/benchmarks/figures.tsv"
    script:
        "../scripts/figures.py"
