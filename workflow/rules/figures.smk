# Each paper figure and the runs it draws: (scene, method; None: both). Rule figures makes
# those the sweep has runs for.
FIGURES = {"fig04_couette_profiles": ("couette", None), "fig05_couette_density": ("couette", None),
           "fig06_couette_cpu_time": ("couette", None),
           "fig08_cavity_wcsph_ghia": ("cavity", "wcsph"),
           "fig09_cavity_isph_ghia": ("cavity", "isph"), "fig10_cavity_density": ("cavity", None),
           "fig11_cavity_cpu_time": ("cavity", None), "cavity_flow": ("cavity", None),
           "cavity_steady": ("cavity", None), "cavity_divergence": ("cavity", None)}
FIGURE_FILES = [f"{RESULTS}/figures/{name}.png" for name, (scene, method) in FIGURES.items()
                if scene in config["sweep"]["scenes"]
                and method in (None, *config["sweep"]["methods"])]


if FIGURE_FILES:

    rule figures:
        input:
            runs=run_files(),
            reference=reference_files(),
            # ISPH on the other Poisson solver, for Figs. 6 and 11 (campaign solvers)
            solvers=[f for f in campaign_files("solvers") if f not in run_files()]
            if "solvers" in CAMPAIGNS else [],
        output:
            [report(path, category="paper figures",
                    caption=f"../report/{os.path.splitext(os.path.basename(path))[0]}.rst")
             for path in FIGURE_FILES],
        log:
            f"{RESULTS}/logs/figures.log",
        benchmark:
            f"{RESULTS}/benchmarks/figures.tsv"
        script:
            "../scripts/figures.py"
