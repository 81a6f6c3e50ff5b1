# The findings (`snakemake --cores 2 findings`): docs/findings.md and the README's findings
# block, rendered from the committed tables by the templates in workflow/report/. The tables
# are read as they are, not rebuilt from run files (a clone has none), so the rule names
# them as params, not inputs; a rule without outputs runs whenever it is asked for.
from sphstudy.study.findings import TABLES


rule findings:
    params:
        template=os.path.join(workflow.basedir, "workflow", "report", "findings.md.j2"),
        readme_template=os.path.join(workflow.basedir, "workflow", "report", "readme.md.j2"),
        results=RESULTS,
        tables=[f"{RESULTS}/{path}" for path in TABLES.values()],
        out="docs/findings.md",
        readme="README.md",
    log:
        f"{RESULTS}/logs/findings.log",
    script:
        "../scripts/findings.py"
