"""Prints the README's set-up commands, one per line: the first ```bash block of README.md."""

import sys
from pathlib import Path

lines = Path(sys.argv[1] if len(sys.argv) > 1 else "README.md").read_text().splitlines()
start = lines.index("```bash") + 1
end = lines.index("```", start)
for line in lines[start:end]:
    if line.strip() and not line.lstrip().startswith("#"):
        print(line)
