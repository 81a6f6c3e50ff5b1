"""Rule findings: docs/findings.md and the README's findings block, rendered from the tables
(each file written atomically, the README only where its block changes)."""
import sys
from pathlib import Path

from sphstudy.runner.io import atomic
from sphstudy.study.findings import FindingsError, render, splice

p = snakemake.params
try:
    document = render(p.template, p.results)
    readme = splice(Path(p.readme).read_text(), render(p.readme_template, p.results))
except FindingsError as e:      # one line naming the table, row or column
    sys.exit(f"sphstudy findings: {e}")
for path, text in ((p.out, document), (p.readme, readme)):
    if not Path(path).exists() or Path(path).read_text() != text:
        with atomic(path) as tmp:
            Path(tmp).write_text(text)
