# One simulation per (scene, method, N): results/runs/{scene}/{method}_N{n}.nc


def run_params(wildcards):
    """Every solver parameter of one run: a change to any of them reruns that run only."""
    p = dict(config["params"].get("all") or {})
    p.update(config["params"].get(wildcards.method) or {})
    times = config["scenes"][wildcards.scene]
    p["t_end"] = times["t_end"]
    p["t_out"] = ",".join(f"{t:g}" for t in times["t_out"])
    p["dt_mode"] = config["dt_mode"]
    if config.get("dt") is not None:
        p["dt"] = config["dt"]
    if wildcards.method == "isph":
        p["poisson_solver"] = config["poisson_solver"]
    return p


def run_files():
    s = config["sweep"]
    return expand(f"{RESULTS}/runs/{{scene}}/{{method}}_N{{n}}.nc", scene=s["scenes"],
                  method=s["methods"], n=s["n"])


rule simulate:
    output:
        f"{RESULTS}/runs/{{scene}}/{{method}}_N{{n}}.nc",
    params:
        sets=lambda wc: " ".join(f"--set {k}={v}" for k, v in sorted(run_params(wc).items())),
    threads: config["threads"]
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
    shell:
        "sphstudy run --quiet --scene {wildcards.scene} --method {wildcards.method} "
        "--n {wildcards.n} --threads {threads} {params.sets} --checkpoint-every 60 --resume "
        "--out {output} > {log} 2>&1"
