rule summary:
    input:
        runs=run_files(),
        reference=reference_files(),
    output:
        f"{RESULTS}/summary.csv",
    log:
        f"{RESULTS}/logs/summary.log",
    script:
        "../scripts/summary.py"
