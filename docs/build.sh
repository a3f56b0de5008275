#!/bin/sh
# Build the documentation into site/ (only if MkDocs is installed; it is not a dependency).
set -e
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
[ -x "$PY" ] || PY=python3
"$PY" docs/gen_api.py
if "$PY" -c "import mkdocs" 2>/dev/null; then
    "$PY" -m mkdocs build --strict -f docs/mkdocs.yml
else
    echo "MkDocs is not installed: generated the API pages in docs/pages/api/ only."
    echo "To build the site: pip install mkdocs && sh docs/build.sh"
fi
