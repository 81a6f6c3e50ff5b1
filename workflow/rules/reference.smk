# The cavity's transient reference (src/sphstudy/fdcavity.py: vorticity / stream function on a
# regular grid): the kinetic energy history and the approach to steady state that Ghia's
# steady tables lack, to the cavity's t_end at the study's Re.
from sphstudy.study.campaigns import study_params
from sphstudy.flows.scenes import CAVITY


if reference_files(campaign_scenes()):   # else no run needs it (nor has scenes.cavity)

    rule reference:
        output:
            REFERENCE,
        params:
            cells=config.get("reference", {"cells": 256})["cells"],
            re=study_params(config, "cavity", "isph").get("Re", CAVITY.Re),
            t_end=config["scenes"]["cavity"]["t_end"],
        # before every run: it compiles nothing a run does, so it overlaps the first run's
        # compiling (a second run started then would compile the same functions again)
        priority: 10 ** 9
        log:
            f"{RESULTS}/logs/reference.log",
        benchmark:
            f"{RESULTS}/benchmarks/reference.tsv"
        shell:
            "sphstudy reference --cells {params.cells} --re {params.re} --t-end {params.t_end} "
            "--out {output} > {log} 2>&1"
