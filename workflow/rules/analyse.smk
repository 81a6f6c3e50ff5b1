rule summary:
    input:
        run_files(),
    output:
        f"{RESULTS}/summary.csv",
    log:
        f"{RESULTS}/logs/summary.log",
    script:
        "../scripts/summary.py"
