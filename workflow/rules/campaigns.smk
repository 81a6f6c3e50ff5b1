# Studies beyond the paper (config `campaigns:`): one run file per point of each campaign,
# a table and a figure per campaign. Targets: stability, time_vs_error, variants,
# convergence, poiseuille, gauge, hdx (e.g. `snakemake --cores 2 stability`).
from sphstudy.study.campaigns import run_priority, set_args

TABLES = {"stability": "stability.csv", "time_vs_error": "benchmarks/time_vs_error.csv",
          "variants": "variants.csv", "convergence": "convergence.csv",
          "poiseuille": "poiseuille.csv", "gauge": "gauge.csv", "hdx": "hdx.csv",
          "sound": "sound.csv", "walls": "walls.csv", "solvers": "solvers.csv",
          "ensemble": "ensemble.csv", "steady": "steady.csv", "flow": "flow.csv"}
CAMPAIGN_FIGURES = {"stability": "stability_map", "time_vs_error": "time_vs_error",
                    "variants": "variants_ghia", "convergence": "convergence",
                    "poiseuille": "poiseuille_convergence", "gauge": "pressure_gauge",
                    "hdx": "smoothing_length", "sound": "sound_speed",
                    "walls": "wall_safety_net", "solvers": "poisson_cost",
                    "ensemble": "ensemble", "steady": "steady_re", "flow": "cavity_fields"}

PEER = f"{RESULTS}/benchmarks/peer.csv"


if CAMPAIGNS:

    rule campaign_run:
        output:
            f"{RESULTS}/{{campaign}}/{{name}}.nc",
        params:
            run=lambda wc: "--scene {} --method {} --n {}".format(
                *CAMPAIGNS[wc.campaign][wc.name][:3]),
            sets=lambda wc: set_args(CAMPAIGNS[wc.campaign][wc.name][3]),
        threads: config["threads"]
        priority: lambda wc: run_priority(*CAMPAIGNS[wc.campaign][wc.name][:4])
        resources:
            runtime=config["resources"]["runtime_min"],
            mem_mb=config["resources"]["mem_mb"],
            cpus_per_task=config["threads"],
        log:
            f"{RESULTS}/logs/{{campaign}}/{{name}}.log",
        benchmark:
            f"{RESULTS}/benchmarks/{{campaign}}/{{name}}.tsv"
        wildcard_constraints:
            campaign="|".join(CAMPAIGNS),
            name="[^/]+",
        # exit status 3: a diverged run, its file written (simulate.smk)
        shell:
            "sphstudy run --quiet {params.run} --threads {threads} {params.sets} "
            "--checkpoint-every 60 --resume --out {output} > {log} 2>&1 || [ $? -eq 3 ]"

    for _c in CAMPAIGNS:

        rule:
            name:
                f"{_c}_table"
            input:
                runs=campaign_files(_c),
                reference=reference_files(campaign_scenes(_c)),
                # PySPH's Ghia errors (benchmarks/peer_pysph.py) for the variants figure
                peer=[PEER] if _c == "variants" and os.path.exists(PEER) else [],
            output:
                table=report(f"{RESULTS}/{TABLES[_c]}", category="beyond the paper",
                             subcategory=_c, caption="../report/campaign_table.rst"),
                figure=report(f"{RESULTS}/figures/{CAMPAIGN_FIGURES[_c]}.png",
                              category="beyond the paper", subcategory=_c,
                              caption=f"../report/{CAMPAIGN_FIGURES[_c]}.rst"),
            params:
                campaign=_c,
                names=list(CAMPAIGNS[_c]),
            log:
                f"{RESULTS}/logs/{_c}.log",
            script:
                "../scripts/campaign.py"

        # The target `snakemake <campaign>`: it lists the run files as well, so that a deleted
        # one is redone (Snakemake ignores deleted inputs of an up-to-date output,
        # snakemake/snakemake#1978).
        rule:
            name:
                _c
            input:
                f"{RESULTS}/{TABLES[_c]}",
                f"{RESULTS}/figures/{CAMPAIGN_FIGURES[_c]}.png",
                campaign_files(_c),
