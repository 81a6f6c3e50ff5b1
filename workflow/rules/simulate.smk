# One simulation per (scene, method, N): results/runs/{scene}/{method}_N{n}.nc
from sphstudy.study.campaigns import run_priority, set_args, study_params


def study_priority(wc):
    """The longest runs first (``campaigns.run_priority``)."""
    return run_priority(wc.scene, wc.method, wc.n, study_params(config, wc.scene, wc.method))


rule simulate:
    output:
        f"{RESULTS}/runs/{{scene}}/{{method}}_N{{n}}.nc",
    params:
        sets=lambda wc: set_args(study_params(config, wc.scene, wc.method)),
    threads: config["threads"]
    priority: study_priority
    resources:
        runtime=config["resources"]["runtime_min"],
        mem_mb=config["resources"]["mem_mb"],
        cpus_per_task=config["threads"],
    log:
        f"{RESULTS}/logs/simulate/{{scene}}_{{method}}_N{{n}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/simulate/{{scene}}_{{method}}_N{{n}}.tsv"
    wildcard_constraints:
        scene="[a-z]+",
        method="[a-z]+",
        n="[0-9]+",
    # exit status 3: the run diverged; its file is written and records it (a result of the
    # study, e.g. the stability map's crosses), so the job succeeds
    shell:
        "sphstudy run --quiet --scene {wildcards.scene} --method {wildcards.method} "
        "--n {wildcards.n} --threads {threads} {params.sets} --checkpoint-every 60 --resume "
        "--out {output} > {log} 2>&1 || [ $? -eq 3 ]"
